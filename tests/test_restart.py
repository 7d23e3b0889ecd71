"""`Solver.restart` gives what a new solver of the same settings gives, to the bit: the tests
share compiled solvers through it (conftest's `shared_solver`), so a difference here would
leak one test's state into the next."""
import numpy as np
import pytest

from tisph.solver import Solver

from conftest import shared_solver


def run(solver, steps=120):
    """Steps by `advance` (fused launches and hand-overs to `step`), then the probes."""
    while solver.steps < steps and solver.advance(max_steps=steps - solver.steps):
        pass
    return solver.measure(), solver.fluid_state(), (solver.t, solver.dt, solver.steps, solver.sorts,
                                                    solver.dt_floor_steps, tuple(solver.excluded), solver.status)


def assert_identical(a, b):
    np.testing.assert_array_equal(a[0], b[0])
    for key in ("x", "v", "rho", "kind"):
        np.testing.assert_array_equal(a[1][key], b[1][key])
    assert a[2] == b[2]


def test_a_restarted_solver_runs_as_a_new_one(small_settings):
    """Even after its models, numbers, integrator and tank motion were changed on the way."""
    def settings():
        return small_settings(motion={"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
                              probes=[{"name": "eta", "type": "elevation", "x": 0.05},
                                      {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}])

    fresh = run(Solver(settings()))
    solver = Solver(settings())
    run(solver, 40)
    solver.set_models(kernel="cubic", density_diffusion="fourtakas")
    solver.set_number("alpha", 0.2)
    solver.set_integrator("verlet")
    solver.motion.amplitude = 0.021
    run(solver, 80)
    solver.restart()
    assert solver.t == 0.0 and solver.steps == 0 and solver.models.kernel == "wendland"
    assert_identical(run(solver), fresh)
    solver.restart()  # and again, from the state the first restart ran to
    assert_identical(run(solver), fresh)


def test_a_solver_restarted_as_other_settings_runs_as_a_new_one_of_them(small_settings):
    """Other numbers (a sound speed, which changes the initial densities too), another density
    diffusion and integrator: `restart(settings)` gives the run of a new solver of them."""
    def settings(**extra):
        return small_settings(motion={"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
                              probes=[{"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}], **extra)

    other = settings(physics={"coefsound": 15.0, "alpha": 0.05, "density_diffusion": "fourtakas"},
                     time={"cfl": 0.15, "integrator": "verlet"}, domain={"excluded_max": 0.05})
    fresh = run(Solver(other))
    solver = Solver(settings())
    run(solver, 40)
    assert solver.can_restart_as(other)
    solver.restart(other)
    assert solver.settings is other and solver.prm.get("c0") == pytest.approx(other.c0, rel=1e-15)
    assert_identical(run(solver), fresh)
    for shape in ({"fluid": {"depth": 0.15}}, {"resolution": {"dp": 0.02}}, {"motion": {"type": "none"}},
                  {"probes": []}):
        changed = small_settings(**{"motion": {"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
                                    "probes": [{"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}], **shape})
        assert not solver.can_restart_as(changed), shape
        with pytest.raises(ValueError):
            solver.restart(changed)


def test_shared_solvers_are_shared_only_for_the_same_shape(small_settings):
    a = shared_solver(small_settings())
    a.step()
    b = shared_solver(small_settings())
    assert b is a and b.steps == 0  # restarted
    c = shared_solver(small_settings(physics={"alpha": 0.05}))
    assert c is a and c.prm.get("alpha") == 0.05  # a runtime number: the same solver, restarted as the new settings
    assert shared_solver(small_settings(fluid={"depth": 0.15})) is not a  # other particles
    assert shared_solver(small_settings(), parallel=True) is not a
