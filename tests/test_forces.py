"""The fused, cell-sorted force pass equals a plain O(N^2) NumPy transcription of the equations.

The reference below is written from SPEC section 3 (continuity, momentum with
Monaghan or laminar viscosity, Molteni-Colagrossi or Fourtakas diffusion between fluid
particles, dynamic boundaries with continuity only), for both kernels and both equations
of state, so any optimisation of the hot loop (reordering, reciprocals, hoisted constants)
must reproduce it to round-off, for every model variant.
"""
import numpy as np
import pytest

from tisph.scene import FLUID
from tisph.solver import Solver

from conftest import shared_solver


def wendland_grad_factor(r, h):
    """F = (dW/dr) / r of W = a (1 - q/2)^4 (2q + 1), a = 7 / (4 pi h^2)."""
    a = 7.0 / (4.0 * np.pi * h * h)
    q = r / h
    return np.where(q < 2.0, -5.0 * a / h ** 2 * (1.0 - 0.5 * q) ** 3, 0.0)


def cubic_grad_factor(r, h):
    """F of the cubic spline, a = 10 / (7 pi h^2): W = a (1 - 1.5 q^2 + 0.75 q^3) gives
    dW/dr = a (-3 q + 2.25 q^2) / h for q < 1; W = a (2 - q)^3 / 4 gives -0.75 a (2 - q)^2 / h."""
    a = 10.0 / (7.0 * np.pi * h * h)
    q = r / h
    with np.errstate(divide="ignore", invalid="ignore"):
        dw_dr = np.where(q < 1.0, a * (-3.0 * q + 2.25 * q * q) / h, -0.75 * a * (2.0 - q) ** 2 / h)
        return np.where(q < 2.0, dw_dr / r, 0.0)


GRAD_FACTOR = {"wendland": wendland_grad_factor, "cubic": cubic_grad_factor}


def equation_of_state(rho, s):
    """(P, c): Tait, P = B ((rho/rho0)^gamma - 1), c = c0 (rho/rho0)^((gamma-1)/2); linear,
    P = c0^2 (rho - rho0), c = c0 (SPEC section 3)."""
    c0, rho0, gamma = s.c0, s["physics.rho0"], s["physics.gamma"]
    if s["physics.eos"] == "linear":
        return c0 ** 2 * (rho - rho0), np.full_like(rho, c0)
    b_tait = c0 ** 2 * rho0 / gamma
    return b_tait * ((rho / rho0) ** gamma - 1.0), c0 * (rho / rho0) ** ((gamma - 1.0) / 2.0)


def hydrostatic_density_difference(z_ab, s):
    """rho_b - rho_a of still water with z_a - z_b = z_ab: the inverse of the EOS at P = rho0 g z_ab."""
    c0, rho0, gamma, g = s.c0, s["physics.rho0"], s["physics.gamma"], s["physics.gravity"]
    if s["physics.eos"] == "linear":
        return rho0 * g * z_ab / c0 ** 2
    return rho0 * ((1.0 + rho0 * g * z_ab / (c0 ** 2 * rho0 / gamma)) ** (1.0 / gamma) - 1.0)


def reference_rates(x, v, rho, kind, s, mass):
    h, g = s.h, s["physics.gravity"]
    alpha, alpha_b, delta = s["physics.alpha"], s["physics.visco_bound_factor"], s["physics.delta"]
    nu, laminar = s["physics.nu"], s["physics.viscosity"] == "laminar"
    p, c = equation_of_state(rho, s)
    eta2 = 0.01 * h * h
    r = x[:, None, :] - x[None, :, :]
    r2 = np.sum(r * r, axis=-1)
    near = (r2 < 4 * h * h) & ~np.eye(len(x), dtype=bool)
    f = np.where(near, GRAD_FACTOR[s["physics.kernel"]](np.sqrt(r2), h), 0.0)
    vab = v[:, None, :] - v[None, :, :]
    dvr = np.sum(vab * r, axis=-1)
    fluid = kind == FLUID
    pair_fluid = fluid[:, None] & fluid[None, :]
    drho = np.sum(mass * dvr * f * (fluid[:, None] | fluid[None, :]), axis=1)
    drho = np.where(fluid, drho, np.sum(mass * dvr * f * fluid[None, :], axis=1))
    cbar = 0.5 * (c[:, None] + c[None, :])
    mu = h * dvr / (r2 + eta2)
    wall = np.where(fluid[None, :], 1.0, alpha_b)
    pi = np.where(dvr < 0, -alpha * wall * cbar * mu / (0.5 * (rho[:, None] + rho[None, :])), 0.0)
    if laminar:  # Lo & Shao 2002
        pi = 0.0 * pi
    coef = mass * ((p[:, None] + p[None, :]) / (rho[:, None] * rho[None, :]) + pi) * f
    acc = -np.sum(coef[:, :, None] * r, axis=1)
    if laminar:
        lam = mass * 4.0 * nu * wall * r2 * f / ((rho[:, None] + rho[None, :]) * (r2 + eta2))
        acc += np.sum(lam[:, :, None] * vab, axis=1)
    acc[:, 1] -= g
    drho_ba = rho[None, :] - rho[:, None]
    if s["physics.density_diffusion"] == "fourtakas":  # Fourtakas et al. 2019
        z_ab = x[:, None, 1] - x[None, :, 1]
        drho_ba = drho_ba - hydrostatic_density_difference(z_ab, s)
    elif s["physics.density_diffusion"] == "none":
        drho_ba = 0.0 * drho_ba
    psi_dot = -2.0 * drho_ba * r2 * f / (r2 + eta2)
    diffusion = np.sum(delta * h * cbar * (mass / rho[None, :]) * psi_dot * pair_fluid, axis=1)
    drho = drho + np.where(fluid, diffusion, 0.0)
    acc[~fluid] = 0.0
    return acc, drho


PASSES = {"symmetric-serial": (False, True), "symmetric-parallel": (True, True), "gather-serial": (False, False),
          "gather-parallel": (True, False)}
VARIANTS = {  # each meets every pass
    "thesis": {},
    "wall-viscosity": {"physics": {"visco_bound_factor": 0.5, "alpha": 0.1}},
    "laminar-fourtakas": {"physics": {"viscosity": "laminar", "nu": 1e-3, "visco_bound_factor": 0.5,
                                      "density_diffusion": "fourtakas"}},
    "no-diffusion": {"physics": {"density_diffusion": "none"}},
    "gamma-7.5": {"physics": {"gamma": 7.5}},
}
MORE_VARIANTS = {  # the other kernel and EOS: one compilation of each pass is enough
    "cubic": {"physics": {"kernel": "cubic"}},
    "linear-fourtakas": {"physics": {"eos": "linear", "density_diffusion": "fourtakas"}},
    "linear-cubic-laminar": {"physics": {"eos": "linear", "kernel": "cubic", "viscosity": "laminar", "nu": 1e-3}},
}
CASES = [pytest.param(extra, *PASSES[p], id=f"{v}-{p}") for v, extra in VARIANTS.items() for p in PASSES] + \
        [pytest.param(extra, *PASSES[p], id=f"{v}-{p}") for v, extra in MORE_VARIANTS.items()
         for p in ("symmetric-parallel", "gather-serial")]


SHAKEN = {"motion": {"type": "sinusoid", "amplitude": 0.02, "period": 0.3}}
_DISORDERED = []


def disordered_state(small_settings):
    """A disordered, moving state of the shaken small tank (300 steps), made once: the force
    pass of every variant and traversal is checked at it."""
    if not _DISORDERED:
        solver = shared_solver(small_settings(**SHAKEN))
        for _ in range(300):
            assert solver.step()
        _DISORDERED.append(solver.save_state())
    return _DISORDERED[0]


@pytest.mark.parametrize("extra, parallel, symmetric", CASES)
def test_force_pass_matches_the_plain_transcription(small_settings, extra, parallel, symmetric):
    """Both pair passes (symmetric on CPU, gather on GPUs), each in its one-thread and
    multi-thread compilation, and on CPU the listed pass that follows a traversal."""
    s = small_settings(**SHAKEN, **extra)
    solver = shared_solver(s, parallel=parallel, symmetric=symmetric)  # the variants differ in models and numbers
    solver.load_state(disordered_state(small_settings))
    solver.measure()  # sort and evaluate at that state
    ps = solver.particles
    d = ps.state.to_numpy()
    order = np.argsort(d["pid"])
    x, v, rho, kind = (d[k][order] for k in ("x", "v", "rho", "kind"))
    assert np.abs(v[kind == FLUID]).max() > 0.01
    ref_acc, ref_drho = reference_rates(x, v, rho, kind, s, solver.initial.mass(s["physics.rho0"]))
    passes = [False, True] if symmetric else [False]
    for listed in passes:  # the traversal of measure(), then its list at the same state
        if listed:
            assert solver.interaction.has_list
            solver.interaction.evaluate(solver.models, listed=True)
        acc, drho = ps.acc.to_numpy()[order], ps.drho.to_numpy()[order]
        np.testing.assert_allclose(acc, ref_acc, rtol=1e-9, atol=1e-9 * np.abs(ref_acc).max())
        np.testing.assert_allclose(drho, ref_drho, rtol=1e-9, atol=1e-9 * np.abs(ref_drho).max())


def test_fourtakas_removes_the_hydrostatic_bias_of_molteni(small_settings):
    """Water at rest at hydrostatic density: the only density rate is the diffusion term.

    Molteni-Colagrossi diffuses the hydrostatic density gradient itself (largest where the
    kernel is cut by the surface or the walls); Fourtakas et al. subtract that part.
    """
    rates = {}
    for name in ("molteni", "fourtakas"):
        solver = shared_solver(small_settings(physics={"density_diffusion": name}))
        solver.measure()
        fluid = solver.particles.state.kind.to_numpy() == FLUID
        rates[name] = np.abs(solver.particles.drho.to_numpy()[fluid]).max()
    assert rates["molteni"] > 1.0  # kg/m^3/s: a real spurious flux
    assert rates["fourtakas"] < 0.05 * rates["molteni"]


def reference_turbulence_acc(x, v, rho, kind, s, mass):
    """SPEC section 4: the SPS / mixing-length stress divergence, written out pair by pair."""
    h, dp, cs, ci = s.h, s.dp, s["physics.cs"], s["physics.ci"]
    r = x[:, None, :] - x[None, :, :]
    r2 = np.sum(r * r, axis=-1)
    f = np.where(r2 < 4 * h * h, wendland_grad_factor(np.sqrt(r2), h), 0.0)
    grad_w = f[:, :, None] * r
    fluid = kind == FLUID
    # grad v_a[i, j] = sum_b m/rho_b (v_b - v_a)_i (grad W_ab)_j over all neighbours
    dv = v[None, :, :] - v[:, None, :]
    grad = np.einsum("ab,abi,abj->aij", mass / rho[None, :] * np.ones_like(f), dv, grad_w)
    strain = 0.5 * (grad + np.transpose(grad, (0, 2, 1)))
    s2 = 2.0 * np.sum(strain * strain, axis=(1, 2))
    delta = np.sqrt(2 * dp * dp) / 2 if s["physics.turbulence"] == "sps" else h
    nu_t = (cs * delta) ** 2 * np.sqrt(s2)
    eye = np.eye(2)[None]
    tau = nu_t[:, None, None] * (2 * strain - 2 / 3 * np.trace(strain, axis1=1, axis2=2)[:, None, None] * eye)
    if s["physics.turbulence"] == "sps":
        tau -= (2 / 3 * ci * delta ** 2 * s2)[:, None, None] * eye
    tau[~fluid] = 0.0
    t_over_rho = tau / rho[:, None, None]
    pair = t_over_rho[:, None] + t_over_rho[None, :]  # T_b = 0 for walls already
    acc = mass * np.einsum("abij,abj->ai", pair, grad_w)
    acc[~fluid] = 0.0
    return acc


@pytest.mark.parametrize("symmetric", [True, False], ids=["symmetric", "gather"])
@pytest.mark.parametrize("model", ["sps", "mixing_length"])
def test_turbulence_term_matches_the_plain_transcription(small_settings, model, symmetric):
    s = small_settings(**SHAKEN, physics={"viscosity": "laminar", "nu": 1e-4, "turbulence": model, "cs": 0.6})
    solver = shared_solver(s, symmetric=symmetric)
    solver.load_state(disordered_state(small_settings))
    solver.measure()
    with_model = solver.particles.acc.to_numpy()
    if symmetric:  # the CPU's listed pass at the same state, which has its own stress loop
        solver.interaction.evaluate(solver.models, listed=True)
        np.testing.assert_allclose(solver.particles.acc.to_numpy(), with_model, rtol=1e-12,
                                   atol=1e-12 * np.abs(with_model).max())
    solver.set_models(turbulence="none")
    solver.measure()  # the same state without the model
    without = solver.particles.acc.to_numpy()
    d = solver.particles.state.to_numpy()
    order = np.argsort(d["pid"])
    x, v, rho, kind = (d[k][order] for k in ("x", "v", "rho", "kind"))
    s.values["physics.turbulence"] = model
    ref = reference_turbulence_acc(x, v, rho, kind, s, solver.initial.mass(s["physics.rho0"]))
    got = (with_model - without)[order]
    assert np.abs(ref).max() > 1e-3 * np.abs(with_model).max()  # the term is not negligible here
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-8 * np.abs(ref).max())


@pytest.mark.parametrize("scene", ["sloshing", "periodic-channel"])
def test_symmetric_and_gather_passes_give_the_same_run(small_settings, scene):
    """The CPU's symmetric pass only reorders the sums of the gather pass (used on GPUs):
    after 150 steps the probes and every particle agree to round-off."""
    from tisph.config import load_settings

    from conftest import SCENES

    if scene == "sloshing":
        s = lambda: small_settings(motion={"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
                                   probes=[{"name": "eta", "type": "elevation", "x": 0.05},
                                           {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}])
    else:
        s = lambda: load_settings(SCENES / "poiseuille.toml", {"physics.density_diffusion": "molteni"})
    runs = []
    for symmetric in (True, False):
        solver = Solver(s(), symmetric=symmetric)
        for _ in range(150):
            assert solver.step()
        runs.append((solver.measure(), solver.fluid_state()))
    (probes_s, fluid_s), (probes_g, fluid_g) = runs
    np.testing.assert_allclose(probes_s, probes_g, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fluid_s["x"], fluid_g["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fluid_s["v"], fluid_g["v"], rtol=0, atol=1e-10 * np.abs(fluid_g["v"]).max())
