"""SPS and mixing-length turbulence: limits, the one term that separates them, and memory."""
import numpy as np
import pytest

from tisph.scene import FLUID
from tisph.solver import Solver
from tisph.models.turbulence import sps_delta

from conftest import shared_solver

COLLAPSE = {"depth": 0.15, "x_min": 0.0, "x_max": 0.15}
LAMINAR = {"viscosity": "laminar", "nu": 1e-5}


def collapse(small_settings, **physics):
    """A water column collapsing in the small tank, laminar viscosity plus `physics`."""
    return small_settings(fluid=COLLAPSE, physics={**LAMINAR, **physics})


def run(solver, steps=60):
    for _ in range(steps):
        assert solver.step()
    return solver.fluid_state()


def test_sps_with_zero_constants_is_laminar_to_round_off(small_settings):
    laminar = run(shared_solver(collapse(small_settings)))
    zero = run(shared_solver(collapse(small_settings, turbulence="sps", cs=0.0, ci=0.0)))
    np.testing.assert_allclose(zero["x"], laminar["x"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(zero["v"], laminar["v"], rtol=0, atol=1e-12)


def stress_by_id(solver):
    solver.measure()
    order = np.argsort(solver.particles.state.pid.to_numpy())
    kind = solver.particles.state.kind.to_numpy()[order]
    return solver.interaction.tau.to_numpy()[order][kind == FLUID]


def test_sps_and_mixing_length_differ_exactly_by_the_isotropic_term(small_settings):
    """With the same length scale (C_s h of mixing length = C_s Delta of SPS) the two
    stresses differ by -2/3 C_I Delta^2 |S|^2 on the diagonal, and by nothing else."""
    s = collapse(small_settings, turbulence="sps")
    solver = shared_solver(s)
    run(solver)
    saved = solver.save_state()
    sps = stress_by_id(solver)
    solver.set_models(turbulence="mixing_length")
    solver.set_number("cs", s["physics.cs"] * sps_delta(s.dp) / s.h)
    solver.load_state(saved)
    ml = stress_by_id(solver)
    diff = sps - ml
    scale = np.abs(sps).max()
    assert scale > 0
    np.testing.assert_allclose(diff[:, 1], 0.0, atol=1e-12 * scale)  # off-diagonal: equal
    np.testing.assert_allclose(diff[:, 0], diff[:, 2], atol=1e-12 * scale)  # isotropic
    assert np.all(diff[:, 0] <= 1e-12 * scale) and diff[:, 0].min() < -1e-6 * scale  # -2/3 C_I Delta^2 |S|^2


def test_a_model_that_is_off_allocates_nothing(small_settings):
    off = Solver(small_settings())
    on = Solver(small_settings(physics={"turbulence": "sps"}))
    assert off.interaction.tau is None
    extra = on.bytes_per_particle() - off.bytes_per_particle()
    assert extra == pytest.approx(3 * 8)  # one f64 (xx, xz, zz) stress per particle
    off.set_models(turbulence="mixing_length")  # switched on live: allocated then
    assert off.bytes_per_particle() == pytest.approx(on.bytes_per_particle())
