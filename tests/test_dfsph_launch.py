"""DFSPH's steps in one launch (`DfsphSolver.advance`, `tisph.dfsph.launch`) give the run of
`step()` one at a time, to the bit.

The launch calls the same `ti.func`s as the launches of `step`, in the same order, and does
in the kernel what `step` does in Python between them: the time step, the tank's position,
the solves' figures, the failures.  So any difference would be a bug in that transcription,
and the runs are compared bit for bit, failures and exclusions included.
"""
import numpy as np
import pytest

from tisph.dfsph import launch

from conftest import shared_solver, stepped

SHAKEN = {"motion": {"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
          "time": {"scheme": "dfsph"},
          "probes": [{"name": "eta", "type": "elevation", "x": 0.05},
                     {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}]}


@pytest.fixture
def shaken(small_settings):
    from conftest import merge

    return lambda **extra: small_settings(**merge(SHAKEN, extra))


@pytest.fixture
def launches(monkeypatch):
    """(why, steps) of every launch."""
    from conftest import recorded_calls

    return recorded_calls(monkeypatch, launch.SerialSteps, "run", lambda out: (out["why"], out["steps"]))


def record(solver):
    """What two runs are compared on (the solvers are shared, so the state is copied)."""
    state = solver.particles.state
    return {"book": (solver.status, solver.reason, solver.steps, solver.sorts, tuple(solver.excluded), solver.t,
                     solver.dt, solver.figures(), solver.last_error),
            "fields": {name: f.to_numpy() for name, f in (("x", state.x), ("v", state.v), ("q", state.q),
                                                          ("q_v", state.q_v), ("kind", state.kind),
                                                          ("p", solver.particles.p))}}


def assert_same_run(a, b):
    assert a["book"] == b["book"]
    for name, values in a["fields"].items():
        np.testing.assert_array_equal(values, b["fields"][name], err_msg=name)


@pytest.mark.parametrize("physics", [{}, {"viscosity": "laminar", "nu": 1e-4, "turbulence": "sps"}],
                         ids=["artificial", "laminar-sps"])
def test_advance_gives_the_run_of_step_by_step_to_the_bit(shaken, launches, physics):
    """120 steps of a shaken tank (with each viscosity model's and the turbulence stress's
    passes): the same state, time, sorts and solve figures, and the same probes."""
    runs, probes = [], []
    for advance in (False, True):
        solver = stepped(shared_solver(shaken(physics=physics)), 120, advance)
        runs.append(record(solver))
        probes.append(solver.measure())
    assert_same_run(*runs)
    assert probes[0] == probes[1]
    assert np.abs(runs[0]["fields"]["v"]).max() > 0.05  # the water moves
    assert runs[0]["book"][7]["divergence_iterations_mean"] > 1.0  # the solves iterate
    assert len(launches) < 10 and sum(n for _, n in launches) == 120  # many steps a launch


def test_a_launch_holds_at_most_its_share_of_particle_steps(shaken, launches, monkeypatch):
    """A launch ends after PARTICLE_STEPS_PER_LAUNCH / n steps (a run notices a signal and shows
    its progress within about a second); cut short so, the run is the same."""
    solver = shared_solver(shaken())
    monkeypatch.setattr(launch, "PARTICLE_STEPS_PER_LAUNCH", 3 * solver.n_particles)
    fused = record(stepped(solver, 20, advance=True))
    assert_same_run(fused, record(stepped(shared_solver(shaken()), 20, advance=False)))
    assert max(n for _, n in launches) == 3 and len(launches) == 7


def test_advance_stops_at_the_first_step_past_t_stop(shaken, launches):
    solver = stepped(shared_solver(shaken()), 5, advance=False)
    t_stop = solver.t + 7.5 * solver.dt
    assert solver.advance(t_stop)
    assert solver.t >= t_stop > solver.t - solver.dt
    assert launches == [(launch.REACHED, solver.steps - 5)] and solver.steps > 5 + 1


@pytest.mark.parametrize("solve", ["density", "divergence"])
def test_advance_fails_where_step_by_step_fails(shaken, launches, solve):
    """A solve that cannot reach its tolerance within two iterations: the same reason in the
    same step, and the same last good state, kept by both."""
    dfsph = {"max_iterations": 2, f"{solve}_tolerance": 1e-9}
    runs = [record(stepped(shared_solver(shaken(dfsph=dfsph)), 10 ** 4, advance)) for advance in (False, True)]
    assert runs[0]["book"][0] == "unstable" and f"the {solve} solve did not converge" in runs[0]["book"][1]
    assert_same_run(*runs)
    halted = launch.DENSITY_FAILED if solve == "density" else launch.DIVERGENCE_FAILED
    assert launches[-1][0] == halted


@pytest.mark.parametrize("allowed", [0.5, 0.0], ids=["run-goes-on", "run-fails"])
def test_particles_excluded_within_a_launch_are_handled_as_step_handles_them(shaken, launches, allowed):
    """A drop thrown up from just below the top of the grid's box: a drift excludes it within a
    launch, which hands over to Python, which goes on (or fails the run) as after `step`."""
    runs = []
    for advance in (False, True):
        solver = stepped(shared_solver(shaken(domain={"excluded_max": allowed})), 10, advance=False)
        grid, saved = solver.grid, solver.save_state()
        state = saved["particles"]
        fluid = np.flatnonzero(state["kind"] == 0)[0]
        state["x"][fluid] = (0.15, grid.origin[1] + (grid.ncz - 1) * grid.cell_z - 0.1 * solver.settings.dp)
        state["v"][fluid] = (0.0, 2.0)
        solver.load_state(saved)
        runs.append(record(stepped(solver, 20, advance)))
    assert_same_run(*runs)
    status, excluded = runs[0]["book"][0], runs[0]["book"][4]
    assert excluded[0] == 1 and sum(excluded) == 1 and (status == "ok") is (allowed > 0)
    assert launch.EXCLUDED_PARTICLES in {why for why, _ in launches}
