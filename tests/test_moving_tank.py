"""A moving tank: boundary particles follow S(t) exactly; fluid mass is conserved."""
import numpy as np
import pytest

from tisph.motion import Sinusoid

from conftest import shared_solver


def test_boundary_follows_the_motion_and_mass_is_conserved(small_settings):
    s = small_settings(motion={"type": "sinusoid", "amplitude": 0.01, "period": 0.5})
    solver = shared_solver(s)
    nb = solver.particles.n_boundary
    ref = solver.initial.x[:nb]
    motion = Sinusoid(0.01, 0.5)
    mass = solver.initial.mass(1000.0)
    volume0 = np.sum(mass / solver.fluid_state()["rho"])
    while solver.t < 0.15 and solver.step():
        pass
    d = solver.particles.by_id()
    shift = motion.position(solver.t)
    assert abs(shift - 0.01) > 1e-3  # the tank has really moved
    np.testing.assert_allclose(d["x"][:nb, 0], ref[:, 0] + shift, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(d["x"][:nb, 1], ref[:, 1])
    np.testing.assert_allclose(d["v"][:nb, 0], motion.velocity(solver.t), rtol=1e-12)
    f = solver.fluid_state()
    assert solver.status == "ok" and solver.active_fluid() == solver.particles.n_fluid
    volume = np.sum(mass / f["rho"])
    assert volume == pytest.approx(volume0, rel=0.01)  # mass fixed, density consistent
    assert np.abs(f["v"][:, 0]).max() > 1e-3  # the fluid feels the walls


def test_the_fluid_starts_inside_the_displaced_tank(small_settings):
    """S(0) = A: the tank starts displaced, and the water must start inside it, at rest."""
    s = small_settings(motion={"type": "sinusoid", "amplitude": 0.05, "period": 0.5})
    solver = shared_solver(s)
    f = solver.fluid_state()
    walls = solver.particles.by_id()["x"][: solver.particles.n_boundary]
    assert solver.tank_x() == pytest.approx(0.05)
    tank_frame = f["x"][:, 0] - solver.tank_x()
    assert tank_frame.min() == pytest.approx(0.005) and tank_frame.max() == pytest.approx(0.295)
    np.testing.assert_allclose(walls - solver.initial.x[: solver.particles.n_boundary], [[0.05, 0.0]] * len(walls))
    solver.step()
    assert np.abs(solver.fluid_state()["v"]).max() < 0.01  # no particle was pushed out of a wall
