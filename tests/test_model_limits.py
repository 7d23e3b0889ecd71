"""Models where they should work: EOS agreement at small density variations, and density diffusion
(zero on a uniform field, from dense to light, conservative, quieter pressure at rest)."""
import numpy as np
import pytest

from tisph.scene import FLUID

from conftest import shared_solver

PROBES = [{"name": "eta", "type": "elevation", "x": 0.02}, {"name": "p", "type": "pressure", "x": 0.01, "z": 0.05}]
MOTION = {"type": "sinusoid", "amplitude": 0.01, "period": 0.5}


def series(settings, t_end):
    solver = shared_solver(settings)
    rows, next_t = [], 0.0
    while solver.t < t_end:
        if solver.t >= next_t:
            rows.append(solver.measure())
            next_t += 0.01
        assert solver.advance(next_t), solver.reason  # several steps a launch, to the first past next_t
    return solver, np.array(rows)


@pytest.mark.slow
def test_linear_and_tait_eos_agree_while_density_varies_little(small_settings):
    """|rho/rho0 - 1| stays below 0.5% here, where Tait's curvature (gamma - 1)/2 (rho/rho0 - 1)
    changes the pressure by under 2%: the wave and the wall pressure must agree to that."""
    tait_solver, tait = series(small_settings(motion=MOTION, probes=PROBES), 0.4)
    rho = tait_solver.fluid_state()["rho"]  # before the shared solver is restarted for the next run
    _, lin = series(small_settings(motion=MOTION, probes=PROBES, physics={"eos": "linear"}), 0.4)
    assert np.abs(rho / 1000.0 - 1).max() < 0.005
    n = min(len(tait), len(lin))
    response = np.abs(tait[:n, 0] - tait[0, 0]).max()
    assert response > 0.005
    assert np.sqrt(np.mean((tait[:n, 0] - lin[:n, 0]) ** 2)) < 0.02 * response
    p_scale = np.abs(tait[:n, 1]).max()
    assert np.sqrt(np.mean((tait[:n, 1] - lin[:n, 1]) ** 2)) < 0.02 * p_scale
    assert not np.array_equal(tait[:n], lin[:n])  # two different equations of state really ran


def diffusion_rate(small_settings, rho_of, model="molteni"):
    """The density rate that diffusion alone adds, for fluid densities rho_of(x, rho)."""
    rates = {}
    for name in ("none", model):
        solver = shared_solver(small_settings(physics={"density_diffusion": name}))
        d = solver.particles.state.to_numpy()
        fluid = d["kind"] == FLUID
        d["rho"][fluid] = rho_of(d["x"][fluid], d["rho"][fluid])
        solver.particles.restore(d)
        solver.measure()  # sorts the particles: read the rates back in id order
        order = np.argsort(solver.particles.state.pid.to_numpy())
        rates[name] = solver.particles.drho.to_numpy()[order]
    return rates[model] - rates["none"], d, fluid  # d: as loaded, in id order


def test_diffusion_is_zero_on_a_uniform_density_field(small_settings):
    extra, _, fluid = diffusion_rate(small_settings, lambda x, rho: np.full(len(x), 1003.0))
    np.testing.assert_allclose(extra[fluid], 0.0, atol=1e-10)


def test_diffusion_moves_density_from_dense_to_light_and_conserves_mass(small_settings):
    def bump(x, rho):
        out = np.full(len(x), 1000.0)
        out[np.argmin(np.hypot(x[:, 0] - 0.15, x[:, 1] - 0.1))] = 1005.0  # one dense particle mid-tank
        return out
    extra, d, fluid = diffusion_rate(small_settings, bump)
    dense = np.flatnonzero(fluid)[np.argmax(d["rho"][fluid])]
    assert extra[dense] < 0  # the dense particle loses density ...
    near = fluid & (np.hypot(*(d["x"] - d["x"][dense]).T) < 0.02) & (np.arange(len(fluid)) != dense)
    assert near.sum() >= 8 and np.all(extra[near] > 0)  # ... its neighbours gain it
    volume = 1.0 / d["rho"]  # per unit mass: sum_a (m / rho_a) D_a is exactly antisymmetric
    assert abs(np.sum(volume[fluid] * extra[fluid])) < 1e-12 * np.sum(volume[fluid] * np.abs(extra[fluid]))


@pytest.mark.slow
def test_diffusion_lowers_pressure_noise_in_still_water(small_settings):
    """Still water after the start: the pressure's fluctuation in time at two probes, and the
    particles' spread about the hydrostatic line at the end.

    Measured (0.3 m tank, dp = 0.01, 0.1-0.4 s): the probes fluctuate by 27.7 and 21.4 Pa with no
    diffusion, 23.9 and 18.4 with Molteni's, 23.3 and 18.0 with Fourtakas'. The spread about the
    hydrostatic line at 0.4 s is 8.5 Pa with none, 4.5 with Fourtakas, and 21 with Molteni: Molteni's term
    diffuses the hydrostatic density gradient itself (Fourtakas et al. 2019), its known fault.
    """
    probes = [{"name": "p", "type": "pressure", "x": 0.15, "z": 0.05},
              {"name": "p2", "type": "pressure", "x": 0.05, "z": 0.1}]
    wobble, spread = {}, {}
    for name in ("none", "molteni", "fourtakas"):
        solver = shared_solver(small_settings(physics={"density_diffusion": name}, probes=probes))
        rows = []
        while solver.t < 0.4:
            assert solver.advance(max_steps=5 - solver.steps % 5), solver.reason  # several steps a launch
            if solver.t > 0.1 and solver.steps % 5 == 0:
                rows.append(solver.measure())
        wobble[name] = np.std(np.array(rows), axis=0)
        d = solver.particles.state.to_numpy()  # measure() left the state sorted and p evaluated
        fluid = d["kind"] == FLUID
        z, p = d["x"][fluid, 1], solver.particles.p.to_numpy()[fluid]
        deep = z < 0.15  # away from the free surface, where the kernel is cut
        spread[name] = np.std(p[deep] - np.polyval(np.polyfit(z[deep], p[deep], 1), z[deep]))
    for name in ("molteni", "fourtakas"):
        assert np.all(wobble[name] < 0.92 * wobble["none"]), wobble
    assert spread["fourtakas"] < 0.7 * spread["none"], spread
    assert spread["molteni"] > spread["none"], spread  # the hydrostatic bias Fourtakas removes
