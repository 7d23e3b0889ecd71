"""Where a step's wall time goes on CPU: kernels, thread hand-overs, Python.

    python benchmarks/step_profile.py [--dp 0.008] [--steps 100] [--threads 2] [--scheme dfsph]

Prints, for variation 1 at one dp:
1. the wall time of a step, the process CPU time per step, and their ratio (how many
   threads were busy on average);
2. Taichi's kernel profiler per offloaded task (every parallel loop is one task), and the
   wall time left outside the tasks: kernel launches, thread-pool hand-overs, Python;
3. the hand-over itself: a parallel and a serial loop that do next to nothing, and a kernel
   of four such parallel loops (the extra cost of each further parallel task).

This is the profile behind the CPU changes of issue 9 (docs/benchmarks.md). Figures are
printed, never asserted; the VM's timings drift, so compare lines of one run.
"""
import argparse
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def hand_over_costs(ti, repeats: int = 2000) -> dict[str, float]:
    """Microseconds per call of near-empty kernels: one parallel loop, one serial, four parallel."""
    a = ti.field(ti.f64, 4096)

    @ti.kernel
    def parallel_one():
        for i in range(4096):
            a[i] += 1.0

    @ti.kernel
    def serial_one():
        ti.loop_config(serialize=True)
        for i in range(4096):
            a[i] += 1.0

    @ti.kernel
    def parallel_four():
        for i in range(4096):
            a[i] += 1.0
        for i in range(4096):
            a[i] += 1.0
        for i in range(4096):
            a[i] += 1.0
        for i in range(4096):
            a[i] += 1.0

    from tisph.bench import timed_calls

    out = {}
    for name, kernel in (("one parallel loop", parallel_one), ("one serial loop", serial_one),
                         ("four parallel loops", parallel_four)):
        kernel()
        out[name] = timed_calls(kernel, repeats, ti.sync) * 1e6
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dp", type=float, default=0.008)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--threads", type=int, default=0, help="CPU threads (default: Taichi's, one per core)")
    p.add_argument("--scheme", default="wcsph", help="time.scheme: wcsph (default) or dfsph")
    args = p.parse_args(argv)

    import taichi as ti
    from taichi.profiler.kernel_profiler import get_default_kernel_profiler

    from tisph import backend

    options = {"kernel_profiler": True}
    if args.threads:
        options["cpu_max_num_threads"] = args.threads
    backend.init("cpu", "f64", **options)

    from tisph.config import load_settings
    from tisph.schemes import new_solver

    solver = new_solver(load_settings(SCENE, {"resolution.dp": args.dp, "time.scheme": args.scheme}))
    solver.warm_up()
    solver.advance(0.5, 10**6)  # the sloshing under way
    for _ in range(10):
        solver.step()
    ti.sync()
    ti.profiler.clear_kernel_profiler_info()
    sorts = solver.sorts
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(args.steps):
        solver.step()
    ti.sync()
    wall = (time.perf_counter() - t0) / args.steps
    cpu = (time.process_time() - c0) / args.steps
    n = solver.n_particles
    print(f"variation 1, dp = {args.dp:g}: {n} particles, {args.steps} steps, "
          f"{(solver.sorts - sorts) / args.steps:.2f} sorts a step")
    print(f"wall {wall * 1e3:.2f} ms a step ({n / wall * 1e-6:.2f} M particle-steps/s), "
          f"process CPU {cpu * 1e3:.2f} ms a step: {cpu / wall:.2f} threads busy on average")

    profiler = get_default_kernel_profiler()
    profiler._update_records()  # Taichi's own table, read as numbers
    tasks = {}
    for record in profiler._traced_records:
        tasks.setdefault(record.name, [0.0, 0])
        tasks[record.name][0] += record.kernel_time
        tasks[record.name][1] += 1
    total = sum(ms for ms, _ in tasks.values())
    print("\nper offloaded task (ms a step; 'range_for' tasks are parallel loops, 'serial' ones run on the caller):")
    for name, (ms, count) in sorted(tasks.items(), key=lambda kv: -kv[1][0]):
        if ms / args.steps >= 0.005:
            print(f"  {ms / args.steps:7.3f}  x{count / args.steps:.0f}  {name}")
    outside = wall * 1e3 - total / args.steps
    print(f"  tasks {total / args.steps:.2f} ms; outside them (launches, hand-overs, Python) {outside:.2f} ms "
          f"= {outside / (wall * 1e3):.0%} of the wall time")

    print("\nthread-pool hand-over (us a call):")
    for name, us in hand_over_costs(ti).items():
        print(f"  {us:8.1f}  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
