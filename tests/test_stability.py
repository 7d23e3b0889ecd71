"""Known failure modes, reached quickly on a small collapsing column, are flagged, not crashed.

Each case must end with status "unstable", a reason naming what failed, and the last
good state kept (finite, inside the tank).  benchmarks/stability_map.py maps the
slower failures (no viscosity, single precision) on the thesis' tank into
docs/stability.md.
"""
import numpy as np
import pytest

from conftest import advance_to, shared_solver

COLUMN = {"depth": 0.2, "x_min": 0.0, "x_max": 0.15}


@pytest.mark.parametrize("change, t_fail, words", [
    ({"time": {"cfl": 1.0}}, 1.0, ["fluid particles excluded"]),  # stable at CFL 0.2 and 0.6 here
    ({"physics": {"coefsound": 3.0}}, 1.0, ["fluid particles excluded", "density outside"]),  # Mach ~ 0.6
    ({"time": {"integrator": "verlet", "verlet_steps": 10 ** 9}}, 0.2, ["density outside"]),
], ids=["cfl-1.0", "coefsound-3", "verlet-without-euler"])
def test_a_known_failure_is_flagged_with_its_reason(small_settings, change, t_fail, words):
    solver = advance_to(shared_solver(small_settings(fluid=COLUMN, **change)), t_fail)
    assert solver.status == "unstable" and solver.t < t_fail
    for w in words:
        assert w in solver.reason
    assert f"in step {solver.steps + 1}" in solver.reason  # the step that failed, after the last good one
    fluid = solver.fluid_state()
    ok = fluid["kind"] == 0
    assert np.all(np.isfinite(fluid["x"][ok])) and np.all(fluid["x"][ok, 1] > -0.01)


def test_the_same_column_is_stable_with_the_thesis_settings(small_settings):
    """The negative control: nothing above fails because of the column itself."""
    solver = advance_to(shared_solver(small_settings(fluid=COLUMN)), 0.5)
    assert solver.status == "ok" and solver.t >= 0.5


def test_density_error_measures_the_compressibility_a_sound_speed_allows(small_settings):
    """max |rho/rho0 - 1| grows as c0 falls (like 1/coefsound^2) and matches the particles' densities."""
    errors = {}
    for coefsound in (20.0, 6.0):
        solver = advance_to(shared_solver(small_settings(fluid=COLUMN, physics={"coefsound": coefsound})), 0.15)
        rho = solver.fluid_state()["rho"]
        assert solver.density_error() == pytest.approx(np.abs(rho / 1000.0 - 1).max(), rel=1e-12)
        errors[coefsound] = solver.density_error()
    assert errors[6.0] > 4 * errors[20.0]
