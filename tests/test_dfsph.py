"""DFSPH (`time.scheme = "dfsph"`): the pressure system against a NumPy transcription, still
water, every step's tolerance, a shaken tank's volume, the scheme switch and a failure.

On the small tank (0.3 m wide, 0.2 m deep, dp = 0.01 m) the still water settles in a standing
wave: max |eta| 1.9, 2.2, 1.2, 1.0, 1.3 mm over the half seconds from 0.5 to 3 s (WCSPH:
0.2-0.6 mm), and the pressure at depth 3.0-4.0 % above rho g depth over 0.5-1.5 s, then
1.7-2.7 % over 1.5-3 s (WCSPH: 0.1-2.9 %).  At 0.1 m deep it settles from 2.8-3.3 % above
rho g depth (1,008-1,013 Pa) to 1.2-2.1 % (993-1,002 Pa) somewhere in 1.5-2.5 s, at a moment
that moves with round-off (`physics.alpha` moved by 1e-7 moves it by up to half a second), and
from 2.5 to 5 s it stays within 0.6 %.  The discrete gradient of a linear field on this
lattice is 3.6 % weak (Wendland, h = 1.3 dp), so a still column needs a pressure up to that
much above rho g depth where the lattice is whole; at h = 1.5 dp, 0.8 % weak, the column is
within 1 % of rho g depth at depths of 0.05 and 0.10 m.
"""
import numpy as np
import pytest

from tisph.dfsph.solver import DfsphSolver
from tisph.schemes import new_solver

DEPTH = 0.2
ZS = (0.03, 0.1)
PROBES = [{"name": "eta", "type": "elevation", "x": 0.15}] + [
    {"name": f"p{i}", "type": "pressure", "x": 0.15, "z": z} for i, z in enumerate(ZS)]
SHAKEN = {"motion": {"type": "sinusoid", "amplitude": 0.02, "period": 0.3}}
DFSPH = {"time": {"scheme": "dfsph"}}


@pytest.fixture(scope="module")
def still():
    from conftest import SMALL_TANK, merge
    from tisph.config import settings_from_dict

    solver = new_solver(settings_from_dict(merge(SMALL_TANK, {**DFSPH, "probes": PROBES})))
    assert isinstance(solver, DfsphSolver)
    rows, errors = [], []
    while solver.t < 4.5:
        assert solver.step(), solver.reason
        errors.append((solver.last_error["density"], solver.last_error["divergence"]))
        if solver.t > 2.0 and solver.steps % 5 == 0:
            rows.append([solver.t, *solver.measure()])
    return solver, np.array(rows), np.array(errors)


def test_still_water_is_hydrostatic_and_stays_still(still):
    """From 2 s on, once the column has settled (the pressure at 0.1 m settles by about 1 %
    somewhere in 1.5-2.5 s, at a moment that moves with round-off: the module's docstring), the pressure is
    within 1 % from the first half second to the last, 2 s later."""
    solver, rows, _ = still
    first, last = rows[:, 0] < 2.5, rows[:, 0] >= 4.0
    for i, z in enumerate(ZS):
        ratio = rows[last, 2 + i].mean() / (1000.0 * 9.81 * (DEPTH - z))
        assert 1.0 < ratio < 1.036  # rho g depth, and up to the 3.6 % the lattice's gradient misses
        assert rows[first, 2 + i].mean() == pytest.approx(rows[last, 2 + i].mean(), rel=0.01)  # no drift
    assert np.abs(rows[:, 1]).max() < 0.2 * 0.01  # the surface within dp/5 of the still level
    assert np.abs(solver.fluid_state()["v"]).max() < 0.1  # m/s, against sqrt(g h) = 1.4 m/s
    assert solver.active_fluid() == solver.particles.n_fluid


def test_with_a_wider_kernel_still_water_is_within_one_percent_of_rho_g_depth():
    """At h = 1.5 dp the lattice's discrete gradient of a linear field is 0.8 % short, not 3.6 %
    (Wendland; a NumPy sum over the lattice, below): the still column's pressure at depths 0.05
    and 0.10 m is within 1 % of rho g depth in every half second from 0.5 to 2.5 s (it reads
    1.001-1.008).  Nearer the bottom it reads up to 1.6 % high (docs/dfsph.md)."""
    from conftest import SMALL_TANK, merge
    from tisph.config import settings_from_dict

    h = 1.5  # h / dp; lengths in dp below
    a_d = 7.0 / (4.0 * np.pi * h * h)
    lx, lz = np.meshgrid(np.arange(-4, 5), np.arange(-4, 5))  # the lattice around a particle
    q = np.hypot(lx, lz) / h
    inside = q < 2.0
    w = a_d * (1 - q / 2) ** 4 * (2 * q + 1)  # Wendland C2 in 2-D
    f = a_d * (-5.0 / h ** 2) * (1 - q / 2) ** 3  # (dW/dr) / r
    # the gradient of p = x, sum_b V_b (x_b - x_a) F r_ab, with V = 1 / sum W (the lattice mass)
    gradient = (-(lx ** 2) * f)[inside].sum() / w[inside].sum()
    assert gradient == pytest.approx(0.9923, abs=1e-4)
    zs = (0.1, 0.15)
    probes = [{"name": f"p{i}", "type": "pressure", "x": 0.15, "z": z} for i, z in enumerate(zs)]
    solver = new_solver(settings_from_dict(merge(SMALL_TANK, {**DFSPH, "probes": probes,
                                                              "resolution": {"coefh": h / np.sqrt(2.0)}})))
    rows = []
    while solver.t < 2.5:
        assert solver.step(), solver.reason
        if solver.t > 0.5 and solver.steps % 5 == 0:
            rows.append([solver.t, *solver.measure()])
    rows = np.array(rows)
    halves = [(rows[:, 0] >= 0.5 + 0.5 * k) & (rows[:, 0] < 1.0 + 0.5 * k) for k in range(4)]
    for i, z in enumerate(zs):
        ratios = [rows[half, 1 + i].mean() / (1000.0 * 9.81 * (DEPTH - z)) for half in halves]
        assert ratios == pytest.approx([1.0] * 4, abs=0.01)
        assert abs(ratios[-1] - ratios[0]) < 0.005  # no drift over the 2 s


def test_every_step_meets_both_tolerances(still):
    solver, _, errors = still
    assert solver.steps > 500 and solver.cap_hits == 0
    assert errors[:, 0].max() <= solver.settings["dfsph.density_tolerance"]
    assert errors[:, 1].max() <= solver.settings["dfsph.divergence_tolerance"]
    figures = solver.figures()
    assert figures["density_iterations_max"] <= 100 and figures["divergence_iterations_max"] <= 100
    # still water: the long-wave Courant number sets dt, wave_cfl dp / sqrt(g depth) = 3.6 ms
    assert solver.dt == pytest.approx(0.5 * 0.01 / np.sqrt(9.81 * DEPTH), rel=1e-12)


def _system(solver):
    """A NumPy transcription of the pressure system over the solver's neighbour list
    (solve.py's docstring): returns U (q -> u of every fluid particle), the density rate
    D (velocity -> D rho / Dt) and the fluid mask."""
    ps, lists = solver.particles, solver.passes
    st = ps.state.to_numpy()
    x, fluid, m = st["x"], st["kind"] == 0, solver.prm.get("m")
    count, partner = lists.count.to_numpy(), lists.partner.to_numpy()
    factor = lists.factor.to_numpy().astype(np.float64)  # F is kept in 32 bits (passes.FACTOR_TYPE)
    n = ps.n
    grad = {}
    for a in range(n):
        for j in range(count[a]):
            b = partner[a, j]
            grad[a, b] = m * factor[a, j] * (x[a] - x[b])  # m grad W_ab
    for (a, b), g in grad.items():  # each pair listed from both sides, with opposite gradients
        assert np.allclose(grad[b, a], -g, rtol=1e-12, atol=0.0)
    U = np.zeros((2 * n, n))
    D = np.zeros((n, 2 * n))
    for (a, b), g in grad.items():
        if fluid[a]:
            U[2 * a:2 * a + 2, a] += g
            U[2 * a:2 * a + 2, b] += g
        D[a, 2 * a:2 * a + 2] += g
        D[a, 2 * b:2 * b + 2] -= g
    return U, D, fluid, st


def _shaken_before_a_density_solve(small_settings):
    """A DFSPH solver after 20 steps of the shaken small tank, its list fresh and v* = v + dt a
    taken: the solver, dt and the transcription of its system (`_system`)."""
    solver = new_solver(small_settings(**DFSPH, **SHAKEN))
    for _ in range(20):
        assert solver.step(), solver.reason
    solver._refresh()
    system = _system(solver)
    solver.passes.non_pressure(solver.models)
    dt = solver.flow_time_step()
    solver.passes.accelerate(dt)
    return (solver, dt, *system)


def test_the_density_solve_meets_its_constraint_in_a_numpy_transcription(small_settings):
    """After 20 shaken steps: the system is symmetric positive semi-definite with the DFSPH
    factor as its diagonal, and one density solve leaves every active particle's predicted
    density rho + dt D rho/Dt (v) within the tolerance, computed here from the list alone, by a
    push that is the symmetric pressure gradient of the solved q."""
    solver, dt, U, D, fluid, st = _shaken_before_a_density_solve(small_settings)
    p, ps, solve = solver.passes, solver.particles, solver.solver
    A = D @ U
    assert np.abs(A - A.T).max() <= 1e-9 * np.abs(A).max()
    assert np.linalg.eigvalsh(A).min() >= -1e-9 * np.abs(A).max()
    alpha = p.alpha.to_numpy()
    on = alpha > 0.0
    assert np.allclose(np.diag(A)[on & fluid], (st["rho"] / np.where(on, alpha, 1.0))[on & fluid], rtol=1e-9)

    tolerance = solver.settings["dfsph.density_tolerance"]
    v_star = ps.state.v.to_numpy()
    assert solver._solve("density", dt, ps.state.q, False, tolerance)
    active = solve.active.to_numpy() == 1
    v, q = ps.state.v.to_numpy(), ps.state.q.to_numpy()
    push = -dt * (U @ q).reshape(-1, 2)  # the symmetric pressure gradient of the solved q
    assert np.allclose((v - v_star)[fluid], push[fluid], rtol=0.0, atol=1e-9 * np.abs(push).max())
    predicted = st["rho"] + dt * (D @ v.reshape(-1))
    error = np.abs(predicted / 1000.0 - 1.0)[active & fluid]
    assert error.mean() <= tolerance and error.max() <= 10 * tolerance
    assert q[active].min() >= 0.0 and np.all(q[~active] == 0.0)  # no tension: released, off the set


def test_taking_particles_off_the_set_keeps_u_and_the_residual_those_of_q(small_settings):
    """The set-up and each release update u and the residual over two rings of partners, not
    by a pass over every list (`solve._drop`): after the set-up (q = 0 off the set), a few
    iterations and a release that takes particles in tension off, u is U q and r is b - A q
    (walls regularised) of the transcription, to round-off, and r = 0 off the set."""
    from tisph.dfsph.operator import WALL_REGULARISATION

    solver, dt, U, D, fluid, st = _shaken_before_a_density_solve(small_settings)
    ps, solve = solver.particles, solver.solver
    A = D @ U
    A[~fluid] += WALL_REGULARISATION * np.diag(np.diag(A))[~fluid]
    q = ps.state.q
    b = (st["rho"] + dt * (D @ ps.state.v.to_numpy().reshape(-1)) - 1000.0) / dt ** 2

    def check(after):
        on, qs = solve.active.to_numpy() == 1, q.to_numpy()
        u, r = solve.u.to_numpy(), solve.r.to_numpy()
        push = (U @ qs).reshape(-1, 2)
        assert np.allclose(u[fluid], push[fluid], rtol=0.0, atol=1e-10 * np.abs(push).max()), after
        residual = b - A @ qs
        assert np.allclose(r[on], residual[on], rtol=0.0, atol=1e-10 * np.abs(b[on]).max()), after
        assert np.all(qs[~on] == 0.0) and np.all(r[~on] == 0.0), after
        return on

    solve.begin(dt, q, False, dt * dt)
    before = check("set-up")
    for _ in range(3):
        solve.iterate(q, dt * dt, False)
    tension = before & (q.to_numpy() < 0.0)
    assert tension.sum() > 0  # the release below has particles to take off
    assert solve.release(q) == tension.sum()
    solve.rescore(q, dt * dt)
    after = check("release")
    assert np.array_equal(after, before & ~tension)


@pytest.mark.parametrize("residuals", [False, True], ids=["conjugate-gradients", "conjugate-residuals"])
def test_the_krylov_iterations_follow_a_numpy_transcription(small_settings, residuals):
    """Four iterations of either method (`krylov.py`: CG for the density solve, CR for the
    divergence solve) from the density solve's set-up after 20 shaken steps, against the same
    method written out here on the transcribed system restricted to the active set: q and r
    agree to round-off, and CR's residual falls in M^-1's norm at every iteration, as it must
    (it minimises that norm over a growing space; CG minimises A's energy norm instead)."""
    from tisph.dfsph.operator import WALL_REGULARISATION

    solver, dt, U, D, fluid, st = _shaken_before_a_density_solve(small_settings)
    solve, q = solver.solver, solver.particles.state.q
    A = D @ U
    A[~fluid] += WALL_REGULARISATION * np.diag(np.diag(A))[~fluid]
    b = (st["rho"] + dt * (D @ solver.particles.state.v.to_numpy().reshape(-1)) - 1000.0) / dt ** 2
    solve.begin(dt, q, False, dt * dt)
    on = solve.active.to_numpy() == 1
    A, b, x = A[np.ix_(on, on)], b[on], q.to_numpy()[on]
    m = 1.0 / np.diag(A)  # M^-1, the DFSPH factor's diagonal (the walls' rows regularised)
    r = b - A @ x
    z = m * r
    d, ad = z.copy(), A @ z
    s = z @ ad if residuals else r @ z
    norms = [r @ (m * r)]
    for _ in range(4):
        solve.iterate(q, dt * dt, residuals)
        step = s / (ad @ (m * ad)) if residuals else s / (d @ ad)
        x, r = x + step * d, r - step * ad
        z = m * r
        last, s = s, (z @ (A @ z) if residuals else r @ z)
        d = z + s / last * d
        ad = A @ d
        norms.append(r @ (m * r))
    assert np.allclose(q.to_numpy()[on], x, rtol=0.0, atol=1e-9 * np.abs(x).max())
    assert np.allclose(solve.r.to_numpy()[on], r, rtol=0.0, atol=1e-9 * np.abs(b).max())
    assert norms[-1] < 0.5 * norms[0]  # the iterations do work
    if residuals:
        assert all(later < earlier for earlier, later in zip(norms, norms[1:]))


def test_the_divergence_solve_starts_from_its_damped_warm_start(small_settings):
    """The divergence solve starts from DIVERGENCE_WARM_START of the last step's stiffness on
    its set, and from 0 off it (solve.py)."""
    from conftest import shared_solver
    from tisph.dfsph.solve import DIVERGENCE_WARM_START

    solver = shared_solver(small_settings(**DFSPH, **SHAKEN))
    for _ in range(20):
        assert solver.step(), solver.reason
    q = solver.particles.state.q_v
    before = q.to_numpy()
    assert np.abs(before).max() > 0.0
    solver.solver.begin(solver.dt, q, True, solver.dt)
    on = solver.solver.active.to_numpy() == 1
    assert 0.0 < DIVERGENCE_WARM_START < 1.0
    assert np.array_equal(q.to_numpy()[on], before[on] * DIVERGENCE_WARM_START)
    assert np.all(q.to_numpy()[~on] == 0.0)


def test_a_shaken_tank_keeps_its_volume(small_settings):
    """Volume is lost only to compression: the mean of max(rho / rho0 - 1, 0) over the fluid stays
    below 0.5 % at every output of 1 s of shaking near the first mode, nothing excluded."""
    solver = new_solver(small_settings(**DFSPH, **SHAKEN))
    worst, due = 0.0, 0.0
    while solver.t < 1.0:
        assert solver.advance(due), solver.reason
        if solver.t >= due - 1e-12:
            rho = solver.fluid_state()["rho"]
            worst = max(worst, float(np.maximum(rho / 1000.0 - 1.0, 0.0).mean()))
            due += 0.05
    assert np.abs(solver.fluid_state()["v"]).max() > 0.2  # it sloshes
    assert worst < 0.005 and solver.active_fluid() == solver.particles.n_fluid


def test_the_scheme_switch_changes_the_run_and_switching_back_restores_it(small_settings):
    from conftest import shared_solver

    def run(solver, steps):
        for _ in range(steps):
            assert solver.step()
        return solver.t, solver.fluid_state()["x"]

    wcsph = run(shared_solver(small_settings(**SHAKEN, probes=PROBES)), 200)
    dfsph = run(new_solver(small_settings(**SHAKEN, **DFSPH, probes=PROBES)), 20)
    assert dfsph[0] / 20 > 10 * wcsph[0] / 200  # a step 10x and more WCSPH's
    assert not np.allclose(dfsph[1], wcsph[1])
    again = run(shared_solver(small_settings(**SHAKEN, probes=PROBES)), 200)
    assert again[0] == wcsph[0] and np.array_equal(again[1], wcsph[1])


def test_a_restarted_dfsph_solver_runs_as_a_new_one_to_the_bit(small_settings):
    """`restart()` and `restart(settings)` (other numbers and tolerances, then the first ones
    again): the hydrostatic warm start, the figures and the state come back, so the tests'
    shared solvers (conftest.py) give a new solver's run."""
    def run(solver):
        for _ in range(15):
            assert solver.step(), solver.reason
        return solver.fluid_state()["x"], solver.particles.state.q.to_numpy(), solver.figures()

    first = small_settings(**DFSPH, **SHAKEN)
    solver = new_solver(first)
    x, q, figures = run(solver)
    solver.restart()
    again = run(solver)
    assert np.array_equal(again[0], x) and np.array_equal(again[1], q) and again[2] == figures
    other = small_settings(**SHAKEN, time={"scheme": "dfsph"}, physics={"alpha": 0.05},
                           dfsph={"density_tolerance": 1e-4})
    assert solver.can_restart_as(other)
    solver.restart(other)
    assert not np.array_equal(run(solver)[0], x)
    solver.restart(small_settings(**DFSPH, **SHAKEN))
    back = run(solver)
    assert np.array_equal(back[0], x) and np.array_equal(back[1], q) and back[2] == figures


def test_a_solve_that_cannot_converge_stops_the_run_with_its_reason(small_settings):
    solver = new_solver(small_settings(**SHAKEN, time={"scheme": "dfsph"},
                                       dfsph={"max_iterations": 2, "density_tolerance": 1e-9}))
    while solver.step():
        assert solver.t < 1.0
    assert solver.status == "unstable"
    assert "density solve did not converge" in solver.reason and "dfsph.max_iterations" in solver.reason


def test_tisph_run_under_dfsph_writes_its_figures(tmp_path, capsys):
    """`tisph run --set time.scheme=dfsph`: the probe rows, and summary.json's scheme and solve figures;
    a DFSPH scene with walls thinner than the kernel's support is refused in one line."""
    import json

    from test_bad_input import BASE

    from tisph.cli import main

    scene = tmp_path / "scene.toml"
    scene.write_text(BASE)
    assert main(["run", str(scene), "--out", str(tmp_path / "out"), "--t-end", "0.1",
                 "--set", "time.scheme=dfsph"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["scheme"] == "dfsph"
    assert summary["dfsph"]["divergence_iterations_mean"] >= 1 and summary["dfsph"]["iteration_cap_hits"] == 0
    assert summary["steps"] < 40  # 0.1 s at dt_max = 5 ms and less; WCSPH takes ~1,000 steps here
    times = np.array([float(r.split(",")[0]) for r in (tmp_path / "out" / "probes.csv").read_text().splitlines()[1:]])
    due = 0.01 * np.arange(len(times))  # a row at t = 0, then at the first step past each 0.01 s
    assert len(times) == 11 and times[0] == 0.0 and np.all(times >= due - 1e-12)
    assert np.all(times[1:] < due[1:] + summary["settings"]["dfsph.dt_max"])
    capsys.readouterr()
    assert main(["run", str(scene), "--out", str(tmp_path / "thin"), "--set", "time.scheme=dfsph",
                 "--set", "boundary.layers=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "boundary.layers = 1" in err[0] and "at least 3 layers" in err[0]
    assert not (tmp_path / "thin").exists()


def test_a_too_loose_tolerance_is_flagged_with_the_dfsph_cure(tmp_path):
    """Tolerances of 2 % and 0.5 /s let the shaken column compress by more than 3 %: the run
    ends ok, with a warning that names the tolerances (not WCSPH's sound speed)."""
    import json

    from test_bad_input import BASE

    from tisph.cli import main

    scene = tmp_path / "scene.toml"
    scene.write_text(BASE)
    assert main(["run", str(scene), "--out", str(tmp_path / "out"), "--t-end", "0.5", "--set", "time.scheme=dfsph",
                 "--set", "dfsph.density_tolerance=0.02", "--set", "dfsph.divergence_tolerance=0.5"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["max_density_error"] > 0.03
    assert len(summary["warnings"]) == 1 and "dfsph.density_tolerance" in summary["warnings"][0]
    assert "coefsound" not in summary["warnings"][0]
