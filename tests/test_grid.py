"""The cell-sorted neighbour search finds exactly the pairs a brute-force search finds."""
import numpy as np
import pytest

from tisph import backend
from tisph.grid import Grid
from tisph.particles import Particles
from tisph.scene import FLUID, InitialParticles


def brute_force(x, radius, period_x=0.0):
    r = x[:, None, :] - x[None, :, :]
    if period_x:  # the nearest periodic image
        r[..., 0] -= period_x * np.round(r[..., 0] / period_x)
    d2 = np.sum(r ** 2, axis=-1)
    near = (d2 < radius * radius) & ~np.eye(len(x), dtype=bool)
    ids = np.arange(len(x))
    return near.sum(axis=1), (near * ids[None, :]).sum(axis=1)


@pytest.mark.parametrize("serial, stable", [(True, True), (False, True), (False, False)])
def test_grid_equals_brute_force_including_edges(serial, stable):
    """stable=False is the GPU's atomic placement within a cell, compiled here on CPU."""
    rng = np.random.default_rng(7)
    lo, hi, cell = (-0.1, -0.05), (0.5, 0.3), 0.026
    n = 1500
    x = rng.uniform(lo, hi, size=(n, 2))
    # crowd the four edges and corners of the box, where the padding cells matter
    x[:200, 0] = lo[0] + rng.uniform(0, 1e-3, 200)
    x[200:400, 0] = hi[0] - rng.uniform(1e-9, 1e-3, 200)
    x[400:600, 1] = lo[1] + rng.uniform(0, 1e-3, 200)
    x[600:800, 1] = hi[1] - rng.uniform(1e-9, 1e-3, 200)
    initial = InitialParticles(x, np.full(n, FLUID, np.int32), np.full(n, 1000.0), 0.0, 1.0, 1.0, 0.01, 0.01)
    ps = Particles(initial, backend.real())
    grid = Grid(ps, lo, hi, cell, stable=stable, serial=serial)
    grid.sort()
    count, idsum = np.zeros(n, np.int32), np.zeros(n, np.int32)
    grid.count_neighbours(cell, count, idsum)
    expected_count, expected_idsum = brute_force(x, cell)
    assert expected_count.mean() > 3  # the test has real neighbours to find
    np.testing.assert_array_equal(count, expected_count)
    np.testing.assert_array_equal(idsum, expected_idsum)


@pytest.mark.parametrize("length", [0.3, 0.13])  # many cells, and the fewest allowed (4 of 0.0325 m)
def test_periodic_grid_finds_neighbours_across_the_seam(length):
    rng = np.random.default_rng(11)
    cell, n = 0.026, 900
    x = rng.uniform((0.0, 0.0), (length, 0.2), size=(n, 2))
    x[:150, 0] = rng.uniform(0, 1e-3, 150)  # crowd both sides of the seam
    x[150:300, 0] = length - rng.uniform(1e-9, 1e-3, 150)
    initial = InitialParticles(x, np.full(n, FLUID, np.int32), np.full(n, 1000.0), 0.0, 1.0, 1.0, 0.01, 0.01)
    ps = Particles(initial, backend.real())
    grid = Grid(ps, (0.0, 0.0), (length, 0.2), cell, period_x=length)
    assert grid.cell_x >= cell
    grid.sort()
    count, idsum = np.zeros(n, np.int32), np.zeros(n, np.int32)
    grid.count_neighbours(cell, count, idsum)
    expected_count, expected_idsum = brute_force(x, cell, period_x=length)
    assert (expected_count > brute_force(x, cell)[0]).sum() > 100  # pairs only the seam connects
    np.testing.assert_array_equal(count, expected_count)
    np.testing.assert_array_equal(idsum, expected_idsum)


def test_periodic_grid_needs_four_cells():
    initial = InitialParticles(np.zeros((1, 2)), np.full(1, FLUID, np.int32), np.full(1, 1000.0), 0, 1, 1, 0.01, 0.01)
    with pytest.raises(ValueError, match="fewer than 4 cells"):
        Grid(Particles(initial, backend.real()), (0.0, 0.0), (0.1, 0.2), 0.026, period_x=0.1)


def test_sort_orders_by_cell_and_keeps_every_particle():
    rng = np.random.default_rng(3)
    n = 800
    x = rng.uniform((0, 0), (0.4, 0.4), size=(n, 2))
    initial = InitialParticles(x, np.full(n, FLUID, np.int32), np.linspace(1000, 1010, n), 0.0, 1.0, 1.0, 0.01, 0.01)
    ps = Particles(initial, backend.real())
    grid = Grid(ps, (0.0, 0.0), (0.4, 0.4), 0.03)
    grid.sort()
    cells = ps.cell.to_numpy()
    assert np.all(np.diff(cells) >= 0)
    d = ps.by_id()
    np.testing.assert_array_equal(d["pid"], np.arange(n))
    np.testing.assert_allclose(d["x"], x)  # the permutation carried each particle's data along
    np.testing.assert_allclose(d["rho"], np.linspace(1000, 1010, n))
