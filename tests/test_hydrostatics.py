"""Still water: hydrostatic pressure, a flat surface, nothing through the walls (SPEC section 8)."""
import numpy as np
import pytest

from tisph.solver import Solver

DEPTH = 0.2
PROBE_Z = (0.03, 0.1)
pytestmark = pytest.mark.slow  # 0.8 s of settling


@pytest.fixture(scope="module")
def settled(request):
    from conftest import SMALL_TANK, merge
    from tisph.config import settings_from_dict
    probes = [{"name": f"eta{i}", "type": "elevation", "x": x} for i, x in enumerate((0.05, 0.15, 0.25))]
    probes += [{"name": f"p{i}", "type": "pressure", "x": 0.15, "z": z} for i, z in enumerate(PROBE_Z)]
    s = settings_from_dict(merge(SMALL_TANK, {"time": {"t_end": 1.0}, "probes": probes}))
    solver = Solver(s)
    rows = []
    while solver.t < 0.8 and solver.advance(max_steps=50 - solver.steps % 50):  # several steps a launch
        if solver.t > 0.5 and solver.steps % 50 == 0:  # after the start-up pressure waves
            rows.append(solver.measure())
    return solver, np.array(rows)


def test_pressure_is_hydrostatic(settled):
    solver, rows = settled
    assert solver.status == "ok"
    for i, z in enumerate(PROBE_Z):
        expected = 1000.0 * 9.81 * (DEPTH - z)
        mean = rows[:, 3 + i].mean()
        assert mean == pytest.approx(expected, rel=0.05), (z, mean, expected)


def test_surface_stays_flat(settled):
    _, rows = settled
    assert np.abs(rows[:, :3]).max() < 0.1 * 0.01  # a tenth of dp


def test_no_particle_inside_or_below_a_wall_and_water_at_rest(settled):
    solver, _ = settled
    f = solver.fluid_state()
    x, z = f["x"][:, 0], f["x"][:, 1]
    assert z.min() > 0.0 and x.min() > 0.0 and x.max() < 0.3
    assert np.abs(f["v"]).max() < 0.05  # m/s, against sqrt(g h) = 1.4 m/s
    assert solver.active_fluid() == solver.particles.n_fluid
