"""Would a coarse level cut DFSPH's divergence iterations?  One step's system, offline, in NumPy.

    python benchmarks/dfsph_preconditioner.py [--dp 0.008] [--t0 0.5] [--blocks 4 6] [--block-jacobi 2 3] [--local]

Runs variation 1 under DFSPH to `--t0`, then captures the next step's divergence solve as it
starts (its active set, right-hand side, warm start and the neighbour list) and solves that
system in NumPy, transcribed from `tisph/dfsph/solve.py`, to the solver's own stopping rule
(mean error within `dfsph.divergence_tolerance`, none above `WORST` tolerances):
- by Jacobi-preconditioned CG (its error history matched the solver's while it used CG);
- by Jacobi-preconditioned conjugate residuals, one operator pass an iteration as CG's;
- by CG with an additive two-level preconditioner, M^-1 = D^-1 + P (P^T A P)^-1 P^T, where P
  holds piecewise-constant aggregates of `--blocks` x `--blocks` particle spacings
  (smoothed-aggregation multigrid's coarse space, without the smoothing);
- with `--block-jacobi`, by CG preconditioned by the exact inverse of A's diagonal blocks over
  such aggregates (a local smoother, stronger than the point Jacobi);
- with `--local`, by CG until the mean error is met, then Gauss-Seidel updates of the
  particles above WORST tolerances alone, sweep after sweep, until none is.
Prints the iterations and the first errors of each, over the tolerance.  The coarse matrix is
built by one operator pass per aggregate (a minute or two at dp = 0.008 for 4 x 4 blocks);
`--block-jacobi` and `--local` assemble A as a dense matrix (2.2 GB at dp = 0.008).
Figures are printed, never asserted.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def capture(dp: float, t0: float):
    """The solver after `t0`, and the next divergence solve's system as it starts."""
    from tisph.config import load_settings
    from tisph.schemes import new_solver

    s = load_settings(ROOT / "scenes" / "sloshing_v1.toml", {"resolution.dp": dp, "time.scheme": "dfsph"})
    d = new_solver(s)
    d.warm_up()
    while d.t < t0:
        assert d.advance(t0), d.reason
    solve, lists, held = d.solver, d.passes, {}
    begin = solve.begin

    def begin_and_keep(dt, q, divergence, scale):
        error = begin(dt, q, divergence, scale)
        if divergence and not held:
            held.update(b=solve.rhs.to_numpy(), q=q.to_numpy(), active=solve.active.to_numpy() == 1, scale=scale,
                        state=d.particles.state.to_numpy(), count=lists.count.to_numpy(),
                        partner=lists.partner.to_numpy(), factor=lists.factor.to_numpy().astype(np.float64), alpha=lists.alpha.to_numpy())
        return error

    solve.begin = begin_and_keep
    d._serial = False  # the solve from Python (`begin`), not in one launch
    assert d.step(), d.reason
    return d, held


class System:
    """A q = sum_b m (u_a - u_b) . grad W_ab on the active set, u_a = sum_b m (q_a + q_b) grad W_ab
    (fluid a), a wall's row regularised (solve.py), from the captured list."""

    def __init__(self, held: dict, m: float, regularisation: float):
        st, count = held["state"], held["count"]
        n = len(count)
        self.n, self.x, self.fluid, self.active = n, st["x"], st["kind"] == 0, held["active"]
        self.a = np.repeat(np.arange(n), count)
        self.b = np.concatenate([held["partner"][i, :count[i]] for i in range(n)])
        factor = np.concatenate([held["factor"][i, :count[i]] for i in range(n)])
        self.g = (m * factor)[:, None] * (self.x[self.a] - self.x[self.b])
        self.from_fluid = self.fluid[self.a]
        diagonal = st["rho"] / np.where(held["alpha"] > 0.0, held["alpha"], 1.0)
        wall = ~self.fluid
        self.reg = np.where(wall, regularisation * diagonal, 0.0)
        self.jacobi = np.where(self.active, 1.0 / (diagonal * np.where(wall, 1.0 + regularisation, 1.0)), 0.0)

    def apply(self, q: np.ndarray) -> np.ndarray:
        q = np.where(self.active, q, 0.0)
        a, b, g, f = self.a, self.b, self.g, self.from_fluid
        u = np.zeros((self.n, 2))
        np.add.at(u, a[f], g[f] * (q[a[f]] + q[b[f]])[:, None])
        out = np.zeros(self.n)
        np.add.at(out, a, np.einsum("ij,ij->i", g, u[a] - u[b]))
        return np.where(self.active, out + self.reg * q, 0.0)


def pcg(system: System, rhs, q0, precondition, done, cap: int = 200):
    """Preconditioned CG from q0 until `done(r)` says so (its last item); returns the iterations
    and the history of `done`, and the last q and r."""
    q = q0.copy()
    r = np.where(system.active, rhs - system.apply(q), 0.0)
    z = precondition(r)
    d, rz, history = z.copy(), r @ z, []
    for k in range(cap + 1):
        history.append(done(r))
        if history[-1][-1]:
            return k, history, q, r
        ad = system.apply(d)
        step = rz / (d @ ad)
        q += step * d
        r -= step * ad
        z = precondition(r)
        rz, rz_old = r @ z, rz
        d = z + rz / rz_old * d
    return cap, history, q, r


def pcr(system: System, rhs, q0, precondition, done, cap: int = 200):
    """Preconditioned conjugate residuals (Saad 2003, alg. 6.20 with M^-1): one operator pass
    an iteration, as CG, but minimising the preconditioned residual, not A's energy norm of the
    error; returns as `pcg`."""
    q = q0.copy()
    r = np.where(system.active, rhs - system.apply(q), 0.0)
    z = precondition(r)
    az = system.apply(z)
    d, ad, zaz, history = z.copy(), az.copy(), z @ az, []
    for k in range(cap + 1):
        history.append(done(r))
        if history[-1][-1]:
            return k, history, q, r
        mad = precondition(ad)
        step = zaz / (ad @ mad)
        q += step * d
        r -= step * ad
        z -= step * mad
        az = system.apply(z)
        zaz, zaz_old = z @ az, zaz
        beta = zaz / zaz_old
        d = z + beta * d
        ad = az + beta * ad
    return cap, history, q, r


def aggregates(x: np.ndarray, block: float, dp: float) -> np.ndarray:
    """Each position's aggregate, 0, 1, ...: the square of block x block spacings it lies in."""
    cell = np.floor(x / (block * dp)).astype(np.int64)
    return np.unique(cell[:, 0] * 1_000_000 + cell[:, 1], return_inverse=True)[1]


def two_level(system: System, block: float, dp: float):
    """D^-1 r + P (P^T A P)^-1 P^T r over aggregates of block x block spacings of the active set."""
    on = np.flatnonzero(system.active)
    agg = aggregates(system.x[on], block, dp)
    nc = int(agg.max()) + 1
    coarse = np.zeros((nc, nc))
    for j in range(nc):
        e = np.zeros(system.n)
        e[on[agg == j]] = 1.0
        np.add.at(coarse[:, j], agg, system.apply(e)[on])
    inverse = np.linalg.pinv(coarse)

    def precondition(r):
        rc = np.zeros(nc)
        np.add.at(rc, agg, r[on])
        z = system.jacobi * r
        z[on] += (inverse @ rc)[agg]
        return z

    return precondition, nc


def dense(system: System) -> tuple[np.ndarray, np.ndarray]:
    """A on the active set as a dense matrix (A = U^T U + the walls' regularisation, row by row
    of U: u_k's coefficient is sum_b m grad W_kb for q_k and m grad W_kb for q_b), and the
    active particles' indices."""
    on = np.flatnonzero(system.active)
    at = -np.ones(system.n, np.int64)
    at[on] = np.arange(len(on))
    starts = np.searchsorted(system.a, np.arange(system.n + 1))
    rows, cols, values = [], [], []
    for k in np.flatnonzero(system.fluid):
        s0, s1 = starts[k], starts[k + 1]
        column = np.concatenate([[k], system.b[s0:s1]])
        vector = np.vstack([system.g[s0:s1].sum(axis=0, keepdims=True), system.g[s0:s1]])
        keep = system.active[column]
        j, v = at[column[keep]], vector[keep]
        rows.append(np.repeat(j, len(j)))
        cols.append(np.tile(j, len(j)))
        values.append((v @ v.T).ravel())
    m = len(on)
    flat = np.zeros(m * m)
    np.add.at(flat, np.concatenate(rows) * m + np.concatenate(cols), np.concatenate(values))
    matrix = flat.reshape(m, m)
    matrix[np.arange(m), np.arange(m)] += system.reg[on]
    return matrix, on


def block_jacobi(system: System, matrix: np.ndarray, on: np.ndarray, block: float, dp: float):
    agg = aggregates(system.x[on], block, dp)
    groups = [np.flatnonzero(agg == j) for j in range(int(agg.max()) + 1)]
    inverses = [np.linalg.inv(matrix[np.ix_(g, g)]) for g in groups]

    def precondition(r):
        z, rr = np.zeros(system.n), r[on]
        for g, inverse in zip(groups, inverses):
            z[on[g]] = inverse @ rr[g]
        return z

    return precondition, len(groups)


def cg_then_local(system: System, matrix, on, rhs, q0, done, error_of, worst: float, sweeps_cap: int = 100):
    """Jacobi-PCG until the mean error is met, then Gauss-Seidel updates q_a += r_a / A_aa of the
    particles above `worst` tolerances, sweep after sweep; returns the CG iterations, the sweeps,
    the particle updates and the final (mean, largest) error over the tolerance."""
    k, _, q, r = pcg(system, rhs, q0, lambda r: system.jacobi * r, lambda r: (done(r)[0] <= 1.0,))
    rr, diagonal, updates, sweeps = r[on].copy(), np.diag(matrix).copy(), 0, 0
    while sweeps < sweeps_cap:
        bad = np.flatnonzero(error_of(rr) > worst)
        if not len(bad):
            break
        for i in bad:
            change = rr[i] / diagonal[i]
            q[on[i]] += change
            rr -= matrix[:, i] * change
            updates += 1
        sweeps += 1
    r[on] = rr
    mean, largest, _ = done(r)
    return k, sweeps, updates, mean, largest


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dp", type=float, default=0.008)
    ap.add_argument("--t0", type=float, default=0.5)
    ap.add_argument("--blocks", type=float, nargs="*", default=[4, 6])
    ap.add_argument("--block-jacobi", type=float, nargs="*", default=[])
    ap.add_argument("--local", action="store_true")
    args = ap.parse_args()
    from tisph.dfsph.operator import WALL_REGULARISATION
    from tisph.dfsph.solver import WORST

    d, held = capture(args.dp, args.t0)
    system = System(held, d.prm.get("m"), WALL_REGULARISATION)
    tolerance, rho0 = d.settings["dfsph.divergence_tolerance"], d.settings["physics.rho0"]
    fluid_on = system.active & system.fluid

    def done(r):
        e = np.abs(r) * held["scale"] / rho0
        mean, worst = e[fluid_on].mean(), e[system.active].max()
        return mean / tolerance, worst / tolerance, mean <= tolerance and worst <= WORST * tolerance

    def show(name, k, history, *_):
        first = ", ".join(f"{m:.2f}/{w:.0f}" for m, w, _ in history[:8])
        print(f"{name}: {k} iterations; mean/worst error over the tolerance, from the start: {first}")

    print(f"variation 1, dp = {args.dp:g}, the divergence solve of the step after t = {args.t0:g} s: "
          f"{int(fluid_on.sum())} active fluid particles, {int(system.active.sum())} unknowns")
    show("Jacobi-preconditioned CG (the solver's)", *pcg(system, held["b"], held["q"], lambda r: system.jacobi * r, done))
    show("Jacobi-preconditioned conjugate residuals", *pcr(system, held["b"], held["q"], lambda r: system.jacobi * r, done))
    for block in args.blocks:
        precondition, nc = two_level(system, block, args.dp)
        show(f"two-level, {block:g} x {block:g} dp aggregates ({nc} coarse unknowns)",
             *pcg(system, held["b"], held["q"], precondition, done))
    if args.block_jacobi or args.local:
        matrix, on = dense(system)
        for block in args.block_jacobi:
            precondition, nb = block_jacobi(system, matrix, on, block, args.dp)
            show(f"block Jacobi, {block:g} x {block:g} dp blocks ({nb} blocks)",
                 *pcg(system, held["b"], held["q"], precondition, done))
        if args.local:
            k, sweeps, updates, mean, largest = cg_then_local(
                system, matrix, on, held["b"], held["q"], done,
                lambda r: np.abs(r) * held["scale"] / rho0 / tolerance, WORST)
            print(f"CG to the mean ({k} iterations), then {sweeps} Gauss-Seidel sweeps over the particles above "
                  f"{WORST:g} tolerances: {updates} particle updates of {int(system.active.sum())} unknowns; "
                  f"mean/worst error over the tolerance {mean:.2f}/{largest:.1f}")


if __name__ == "__main__":
    sys.exit(main())
