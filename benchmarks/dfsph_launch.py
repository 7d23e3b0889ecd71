"""DFSPH on CPU: steps in one launch on one thread, against one step at a time, and against threads.

    python benchmarks/dfsph_launch.py [--dp 0.02 0.012] [--t0 1.0] [--steps 100] [--rounds 6] [--synthetic N]

For each dp, variation 1 runs to `--t0` (the sloshing under way) and its state is kept; then,
from that state, in turns (the order rotating each round, so that the machine's drift hits
all alike), `--steps` steps are timed three ways:

- `launch`: one thread, `DfsphSolver.advance`, the steps in one launch (`tisph.dfsph.launch`);
- `step`: one thread, `DfsphSolver.step` one at a time (ten launches a step);
- `threads`: Taichi's thread pool (`parallel=True`), one step at a time, as runs above
  `solver_base.SERIAL_BELOW` particles go.

Prints each way's milliseconds a step (median and range) and the median of the rounds'
ratios.  With `--synthetic N`, first one pass like the solves' u(q) over a made-up list of 21
partners for each of N particles, on one thread and on the pool, 500 times each: what a
second core gives a pass bound by gathers, apart from the solver.  Figures are printed,
never asserted.
"""
import argparse
import statistics
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def compare(dp: float, t0: float, steps: int, rounds: int) -> None:
    from tisph.config import load_settings
    from tisph.schemes import new_solver

    settings = load_settings(SCENE, {"resolution.dp": dp, "time.scheme": "dfsph"})
    one, threads = new_solver(settings, parallel=False), new_solver(settings, parallel=True)
    for solver in (one, threads):
        solver.warm_up()
    while one.t < t0:
        assert one.advance(t0), one.reason
    saved = one.save_state()

    def timed(solver, by_launch: bool) -> float:
        solver.load_state(saved)
        target = solver.steps + steps
        t0 = time.perf_counter()
        while solver.steps < target:
            ok = solver.advance(max_steps=target - solver.steps) if by_launch else solver.step()
            assert ok, solver.reason
        return (time.perf_counter() - t0) / steps * 1e3

    ways = {"launch": lambda: timed(one, True), "step": lambda: timed(one, False),
            "threads": lambda: timed(threads, False)}
    names = list(ways)
    ms = {name: [] for name in names}
    for r in range(rounds):
        for name in names[r % 3:] + names[:r % 3]:
            ms[name].append(ways[name]())
    line = ", ".join(f"{name} {statistics.median(v):.2f} ms ({min(v):.2f}-{max(v):.2f})" for name, v in ms.items())
    ratios = {other: statistics.median(b / a for a, b in zip(ms["launch"], ms[other])) for other in ("step", "threads")}
    print(f"dp = {dp:g}, {one.n_particles} particles, {steps} steps from t = {saved['t']:.3f} s, {rounds} rounds: "
          f"{line}; launch faster than step {ratios['step']:.2f}x, than threads {ratios['threads']:.2f}x", flush=True)


def synthetic_pass(n: int, repeats: int = 500) -> None:
    """u_a = sum_j F_aj (q_a + q_b) (x_a - x_b) over 21 listed partners b near a, timed on one
    thread and on Taichi's thread pool, alternately."""
    import taichi as ti

    from tisph import backend
    from tisph.bench import timed_calls

    backend.init("cpu", "f64")
    partners = 21
    idx = ti.field(ti.i32, (n, 40))
    factor = ti.field(ti.f32, (n, 40))
    x = ti.Vector.field(2, ti.f64, n)
    q = ti.field(ti.f64, n)
    u = ti.Vector.field(2, ti.f64, n)

    @ti.kernel
    def fill():
        for a in range(n):
            x[a] = ti.Vector([a * 1e-3, (a % 97) * 1e-3])
            q[a] = a * 1e-3
            for j in range(partners):
                idx[a, j] = (a + 7 * j - 70 + n) % n
                factor[a, j] = ti.f32(0.5 + 0.01 * j)

    def make(serial: bool):
        @ti.kernel
        def one_pass():
            ti.loop_config(serialize=serial)
            for a in range(n):
                total = ti.Vector([0.0, 0.0])
                for j in range(partners):
                    b = idx[a, j]
                    total += factor[a, j] * (q[a] + q[b]) * (x[a] - x[b])
                u[a] = total
        return one_pass

    fill()
    ways = {"one thread": make(True), "pool": make(False)}
    us = {name: [] for name in ways}
    for _ in range(3):
        for name, kernel in ways.items():
            kernel()
            us[name].append(timed_calls(kernel, repeats, ti.sync) * 1e6)
    print(f"synthetic list pass, {n} particles x {partners} partners: " + ", ".join(
        f"{name} {statistics.median(v):.0f} us ({min(v):.0f}-{max(v):.0f})" for name, v in us.items()), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dp", type=float, nargs="+", default=[0.02, 0.012])
    ap.add_argument("--t0", type=float, default=1.0)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--synthetic", type=int, default=0, metavar="N", help="also time a synthetic list pass of N particles")
    args = ap.parse_args()
    if args.synthetic:
        synthetic_pass(args.synthetic)
    for dp in args.dp:
        compare(dp, args.t0, args.steps, args.rounds)


if __name__ == "__main__":
    main()
