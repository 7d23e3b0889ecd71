"""One neighbour sort a Symplectic step: the mid-step evaluation reuses the cells of level n.

Cells are `CELL_SKIN` wider than the support 2h; the predictor moves a fluid particle by
dt/2 v^n and the walls by S(t + dt/2) - S(t), so while twice the larger fits in the
skin every pair within 2h still lies in neighbouring cells.  Otherwise the solver sorts.
"""
import numpy as np
import pytest

from tisph.scene import FLUID
from tisph.solver import CELL_SKIN, Solver

STEPS = 150


@pytest.fixture
def shaken(small_settings):
    return lambda: small_settings(motion={"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
                                  probes=[{"name": "eta", "type": "elevation", "x": 0.05},
                                          {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}])


def test_reused_cells_give_the_run_of_a_sort_before_every_evaluation(shaken):
    """Against the same solver made to sort twice a step (no skin to spend): after 150 steps
    the probes and every particle agree to round-off; only the order of the sums differs."""
    runs = []
    for reuse in (True, False):
        solver = Solver(shaken())
        if not reuse:
            solver.skin = 0.0
        for _ in range(STEPS):
            assert solver.step()
        assert solver.sorts == (1 if reuse else 2) * STEPS
        runs.append((solver.measure(), solver.fluid_state()))
    (probes_r, fluid_r), (probes_s, fluid_s) = runs
    assert np.abs(fluid_s["v"]).max() > 0.05  # the shaking has set the water moving
    np.testing.assert_allclose(probes_r, probes_s, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fluid_r["x"], fluid_s["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fluid_r["v"], fluid_s["v"], rtol=0, atol=1e-10 * np.abs(fluid_s["v"]).max())


def test_a_half_step_longer_than_the_skin_sorts_again(shaken):
    """The criterion at its edge: fluid speed or tank travel that moves a pair by just more
    than the skin in half a step makes the cells stale; just less keeps them."""
    solver = Solver(shaken())
    solver.step()
    assert solver.skin == pytest.approx(CELL_SKIN * 2.0 * solver.settings.h)
    dt, t = solver.dt, solver.t
    tank_travel = abs(solver.motion.position(t + 0.5 * dt) - solver.motion.position(t))
    assert 2.0 * tank_travel < solver.skin  # the tank alone keeps them
    for factor, hold in ((0.99, True), (1.01, False)):
        solver.interaction.v_max[None] = factor * solver.skin / dt  # moves 2 * dt/2 * v_max
        assert solver._cells_hold_after(t, 0.5 * dt) is hold
    solver.interaction.v_max[None] = 0.0
    solver.skin = 1.01 * 2.0 * tank_travel
    assert solver._cells_hold_after(t, 0.5 * dt)
    solver.skin = 0.99 * 2.0 * tank_travel
    assert not solver._cells_hold_after(t, 0.5 * dt)


def test_fast_water_falls_back_to_a_fresh_sort(shaken):
    """Water thrown sideways far faster than the skin allows: the mid-step sorts again, and the
    step equals that of a solver that always sorts."""
    fast, always = Solver(shaken()), Solver(shaken())
    always.skin = 0.0
    for solver in (fast, always):
        for _ in range(5):
            solver.step()
    v = fast.particles.state.v.to_numpy()
    v[fast.particles.state.kind.to_numpy() == FLUID, 0] += 4.0 * fast.skin / fast.dt
    for solver in (fast, always):
        solver.particles.state.v.from_numpy(v)
        before = solver.sorts
        assert solver.step()
        assert solver.sorts - before == 2
    a, b = fast.fluid_state(), always.fluid_state()
    np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=1e-13)
    np.testing.assert_allclose(a["v"], b["v"], rtol=0, atol=1e-11 * np.abs(b["v"]).max())
