import numpy as np
import pytest

from tisph.models import Eos, eos
from tisph.config import load_settings, settings_from_dict
from tisph.scene import BAFFLE, FLUID, WALL, build_particles

from conftest import SCENES


def min_distance(a, b):
    d2 = np.sum((a[:, None, :] - b[None, :, :]) ** 2, axis=-1)
    return np.sqrt(d2.min())


def test_fluid_block_holds_its_volume_and_the_still_level():
    s = settings_from_dict({"tank": {"length": 0.5, "height": 0.4}, "fluid": {"depth": 0.2},
                            "resolution": {"dp": 0.01}})
    p = build_particles(s)
    fluid = p.x[p.kind == FLUID]
    assert p.still_level == pytest.approx(0.2)
    assert len(fluid) * p.mass(1.0) == pytest.approx(0.5 * 0.2)
    assert fluid[:, 1].max() == pytest.approx(0.2 - 0.005) and fluid[:, 1].min() == pytest.approx(0.005)


def test_walls_surround_the_fluid_at_half_dp_and_nothing_overlaps():
    s = load_settings(SCENES / "sloshing_v1_baffle.toml", {"resolution.dp": 0.02})
    p = build_particles(s)
    fluid, walls, baffle = (p.x[p.kind == k] for k in (FLUID, WALL, BAFFLE))
    assert len(baffle) > 0
    assert min_distance(fluid, walls) >= min(p.dx, p.dz) * (1 - 1e-9)
    assert min_distance(fluid, baffle) >= min(p.dx, p.dz) * (1 - 1e-9)
    assert min_distance(walls, walls[::-1][:1]) == 0.0  # sanity of the helper
    # three layers below the bottom and beside each wall
    assert np.sum(np.isclose(walls[:, 1], -0.5 * p.dz)) > 0 and walls[:, 1].min() == pytest.approx(-2.5 * p.dz)
    assert walls[:, 0].min() == pytest.approx(-2.5 * p.dx) and walls[:, 0].max() == pytest.approx(1.73 + 2.5 * p.dx)
    assert p.length == 1.73 and p.dx == pytest.approx(1.73 / 87)  # exact length, dx within 1% of dp


@pytest.mark.parametrize("dp", [0.0125, 0.008])
def test_walls_and_fluid_share_one_lattice_and_the_exact_tank(dp):
    s = load_settings(SCENES / "sloshing_v2.toml", {"resolution.dp": dp})
    p = build_particles(s)
    cell = p.x / np.array([p.dx, p.dz]) - 0.5
    np.testing.assert_allclose(cell[p.kind != BAFFLE], np.round(cell[p.kind != BAFFLE]), atol=1e-9)
    fluid = p.x[p.kind == FLUID]
    # the fluid fills the tank wall to wall and up to the exact depth, half a cell from each face
    assert fluid[:, 0].min() == pytest.approx(0.5 * p.dx) and fluid[:, 0].max() == pytest.approx(1.73 - 0.5 * p.dx)
    assert p.still_level == pytest.approx(0.5) and fluid[:, 1].max() == pytest.approx(0.5 - 0.5 * p.dz)
    assert abs(p.dx / dp - 1) < 0.01 and abs(p.dz / dp - 1) < 0.01
    assert p.n_fluid * p.mass(1000.0) == pytest.approx(1000.0 * 1.73 * 0.5)


@pytest.mark.parametrize("scene", ["sloshing_v1.toml", "sloshing_v2_baffle.toml"])
def test_tank_scenes_are_mirror_symmetric(scene):
    s = load_settings(SCENES / scene, {"resolution.dp": 0.02})
    p = build_particles(s)
    L = p.length
    for kind in (FLUID, WALL, BAFFLE):
        pts = p.x[p.kind == kind]
        mirrored = np.column_stack([L - pts[:, 0], pts[:, 1]])
        a = pts[np.lexsort((pts[:, 1], np.round(pts[:, 0], 9)))]
        b = mirrored[np.lexsort((mirrored[:, 1], np.round(mirrored[:, 0], 9)))]
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_initial_density_is_hydrostatic():
    s = settings_from_dict({"tank": {"length": 0.5, "height": 0.4}, "fluid": {"depth": 0.2},
                            "resolution": {"dp": 0.01}})
    p = build_particles(s)
    fluid = p.kind == FLUID
    b = s.c0 ** 2 * 1000.0 / 7.0
    pressure = b * ((p.rho[fluid] / 1000.0) ** 7 - 1.0)
    np.testing.assert_allclose(pressure, 1000.0 * 9.81 * (0.2 - p.x[fluid, 1]), rtol=1e-9)
    assert np.all(p.rho >= 1000.0)
    assert eos.density_for_pressure(Eos.LINEAR, 981.0, 1000.0, 10.0, 7.0) == pytest.approx(1009.81)
