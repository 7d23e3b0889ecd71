"""Neighbour sorts only when needed: the cells of a sort serve later evaluations.

Cells are `CELL_SKIN` wider than the support 2h.  The solver bounds how far a fluid
particle has moved since the last sort (each stage moves it by dt/2 v, and v is bounded
by the speed and acceleration the force pass reduces), and the walls move exactly as
the tank; while twice the larger fits in the skin every pair within 2h still lies in
neighbouring cells.  Otherwise, or after a restore or an exclusion, it sorts.

The evaluation that traverses the cells also lists each particle's partners within
2h + skin; while the cells hold, evaluations visit only the listed pairs, each particle
gathering over its own (a loop LLVM vectorizes).
"""
import numpy as np
import pytest

from tisph import forces
from tisph.forces import interaction
from tisph.scene import FLUID
from tisph.solver import CELL_SKIN, Solver

from conftest import shared_solver

STEPS = 150


@pytest.fixture
def shaken(small_settings):
    return lambda: small_settings(motion={"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
                                  probes=[{"name": "eta", "type": "elevation", "x": 0.05},
                                          {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}])


@pytest.mark.parametrize("limit", [None, ("MAX_NEIGHBOURS", 3), ("MAX_OFFSET", 20)],
                         ids=["listed-pairs", "too-many-partners", "partner-too-far-in-memory"])
def test_reused_cells_give_the_run_of_a_sort_before_every_evaluation(shaken, monkeypatch, limit):
    """Against the same solver made to sort before every evaluation (no skin to spend): after
    150 steps the probes and every particle agree to round-off; only the order of the sums
    differs.  Between sorts the pairs come from the neighbour list or, where a particle has
    a partner the list cannot hold, from the cells again."""
    if limit:
        monkeypatch.setattr(interaction, *limit)  # where Interaction reads them
    runs = []
    for reuse in (True, False):
        # a lowered limit is read when a solver is built: not one shared with other tests
        solver = Solver(shaken()) if limit else shared_solver(shaken())
        if not reuse:
            solver.skin = 0.0
        for _ in range(STEPS):
            assert solver.step()
        if reuse:
            assert solver.sorts < STEPS / 4  # one sort serves several steps
            assert solver.interaction.has_list is (limit is None)
        else:
            assert solver.sorts == 2 * STEPS
        runs.append((solver.measure(), solver.fluid_state()))
    (probes_r, fluid_r), (probes_s, fluid_s) = runs
    assert np.abs(fluid_s["v"]).max() > 0.05  # the shaking has set the water moving
    np.testing.assert_allclose(probes_r, probes_s, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fluid_r["x"], fluid_s["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fluid_r["v"], fluid_s["v"], rtol=0, atol=1e-10 * np.abs(fluid_s["v"]).max())


def test_the_listed_pairs_give_the_forces_of_the_cells(shaken):
    """At the same state, some steps after a sort: the list holds every pair within 2h, in
    the order the cells give them, so the sums agree to round-off (the two loops compile to
    different instructions under fast math); one pair missed or doubled would be ~1e-2."""
    solver = shared_solver(shaken())
    with pytest.raises(ValueError, match="no neighbour list"):  # none before the first traversal
        solver.interaction.evaluate(solver.models, listed=True)
    for _ in range(20):
        assert solver.step()
    it, ps = solver.interaction, solver.particles
    assert it.has_list and solver._cells_hold(solver.tank_x())
    fluid, walls = it.listed_partners()
    count = fluid + walls
    assert 0 < count.mean() <= count.max() <= forces.MAX_NEIGHBOURS
    assert walls.sum() > 0  # the fluid-wall loop has pairs to visit
    sums = []
    for listed in (True, False):
        it.evaluate(solver.models, listed=listed)
        sums.append((ps.acc.to_numpy(), ps.drho.to_numpy(), it.acc_max[None], it.dt_cv_min[None]))
    for from_list, from_cells in zip(*sums):
        np.testing.assert_allclose(from_list, from_cells, rtol=1e-12, atol=1e-12 * np.abs(from_cells).max())
    assert np.abs(sums[0][0]).max() > 0.0


def test_the_list_holds_every_pair_within_its_radius_from_both_sides(shaken):
    """Right after a traversal, each particle's listed partners are exactly the particles within
    2h + skin (walls list no walls): every pair from both of its sides, none missed and none
    twice, fluid partners in the first slots and walls in the last; a fluid particle's fluid
    partners are padded with itself to a multiple of LANES, for the vectorized loop."""
    solver = shared_solver(shaken())
    for _ in range(20):
        assert solver.step()
    it, ps = solver.interaction, solver.particles
    it.evaluate(solver.models)  # a traversal at this state lists its pairs
    assert it.has_list
    x, kind, cell = ps.state.x.to_numpy(), ps.state.kind.to_numpy(), ps.cell.to_numpy()
    offsets = it.neighbours.to_numpy().astype(int)
    n_fluid, n_walls = it.neighbour_count.to_numpy(), it.wall_neighbour_count.to_numpy()
    fluid, active = kind == FLUID, cell != solver.grid.out
    r2 = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=-1)
    expected = ((r2 < it.list_radius2) & ~np.eye(len(x), dtype=bool) & (fluid[:, None] | fluid[None, :])
                & active[:, None] & active[None, :])
    slots = it.max_neighbours
    padded = 0
    for a in range(len(x)):
        first = offsets[a, :n_fluid[a]]
        fluid_partners = a + first[first != 0]
        wall_partners = a + offsets[a, slots - n_walls[a]:]
        listed = np.sort(np.concatenate([fluid_partners, wall_partners]))
        np.testing.assert_array_equal(listed, np.nonzero(expected[a])[0])
        assert fluid[fluid_partners].all() and not fluid[wall_partners].any()
        if fluid[a]:
            assert n_fluid[a] % forces.LANES == 0 or n_fluid[a] + n_walls[a] == slots
            padded += np.count_nonzero(first == 0)
    assert padded > 0 and expected.sum() > 0
    listed_fluid, listed_walls = it.listed_partners()  # the counts without the padding
    np.testing.assert_array_equal(listed_fluid + listed_walls, expected.sum(axis=1))


def test_the_cells_hold_while_the_drift_fits_in_the_skin(shaken):
    """The criterion at its edges: fluid drift, tank travel, a restore."""
    solver = shared_solver(shaken())
    solver.step()
    assert solver.skin == pytest.approx(CELL_SKIN * 2.0 * solver.settings.h)
    shift = solver._sorted_at[0]
    for factor, hold in ((0.99, True), (1.01, False)):
        solver._drift = factor * 0.5 * solver.skin
        assert solver._cells_hold(shift) is hold
        solver._drift = 0.0
        assert solver._cells_hold(shift + factor * 0.5 * solver.skin) is hold
    assert solver._cells_hold(shift)
    solver.particles.restore(solver.particles.snapshot())  # positions set from outside
    assert not solver._cells_hold(shift)


def test_the_drift_bounds_how_far_every_particle_has_moved(shaken):
    """Step by step after a sort, the summed bound is at least, and close to, the largest
    displacement of a fluid particle."""
    solver = shared_solver(shaken())
    for _ in range(20):
        solver.step()
    solver.measure()  # a fresh sort: the drift restarts from here
    start, sorts = solver.fluid_state()["x"], solver.sorts
    checked = 0
    for _ in range(30):
        solver.step()
        if solver.sorts != sorts:
            break
        moved = np.linalg.norm(solver.fluid_state()["x"] - start, axis=1).max()
        assert moved <= solver._drift < 1.5 * moved
        checked += 1
    assert checked >= 5


def test_fast_water_falls_back_to_a_fresh_sort(shaken):
    """Water thrown sideways far faster than the skin allows: the mid-step sorts again, and the
    step equals that of a solver that always sorts."""
    runs, kick = [], None
    for always_sort in (False, True):  # one shared solver, restarted for the second run
        solver = shared_solver(shaken())
        if always_sort:
            solver.skin = 0.0
        for _ in range(5):
            solver.step()
        v = solver.particles.state.v.to_numpy()
        kick = 4.0 * solver.skin / solver.dt if kick is None else kick  # the same kick for both
        v[solver.particles.state.kind.to_numpy() == FLUID, 0] += kick
        solver.particles.state.v.from_numpy(v)
        solver.measure()  # sorts, and the forces of level n see the new speed
        before = solver.sorts
        assert solver.step()
        assert solver.sorts - before == 1  # the mid-step sorted again
        runs.append(solver.fluid_state())
    a, b = runs
    np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=1e-13)
    np.testing.assert_allclose(a["v"], b["v"], rtol=0, atol=1e-11 * np.abs(b["v"]).max())
