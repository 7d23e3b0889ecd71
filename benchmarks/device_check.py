"""The GPU checks no session could run yet, as one short script for a lent device machine.

    python benchmarks/device_check.py [--arch cuda] [--out DIR] [--work DIR] [--quick]

On a device machine, which has Python 3.12 and numpy but no Taichi and no network: here, once,

    echo /.whl/ >> .git/info/exclude
    python3 -m pip download --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
        --platform manylinux_2_27_x86_64 -d .whl taichi==1.7.4 dill

(56 MB; with the repository, under the 64 MiB a call carries), then one `run` with carry
[".whl"] and timeout_s 540:

    python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --target /tmp/site .whl/*.whl \
        && PYTHONPATH=/tmp/site PYTHONUNBUFFERED=1 python3 benchmarks/device_check.py --out $OUT

`--arch vulkan --quick` runs the same steps here on software Vulkan in about two minutes (a
dry run: no GPU's figures). Steps, each with its own time limit, each going on after a failure:
1. `tisph doctor`.
2. The shaken small tank of tests/test_vulkan.py (0.1 s) under WCSPH and DFSPH, on the CPU
   and on `--arch`: the steps, DFSPH's iterations a step, and every probe's RMS and KS of the
   GPU run against the CPU run (the thesis' CPU-against-GPU check).
3. `tisph bench` on `--arch`, both schemes, variation 1 at dp 0.008 and 0.004 (with
   `--quick`, 0.02): particle-steps per second and simulated s per wall s.
4. Variation 1 over 0-3 s at dp 0.008 (with `--quick`, 0.02 over 0-0.3 s) on `--arch`, both
   schemes: the wave's RMS and KS against the CPU runs the chart keeps (docs/data/chart).
Prints a line a result and writes `--out`/device_check.json (the runs go to `--work`: a
device machine sends back at most 8 files). Figures are printed, never asserted.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

SCENE = ROOT / "scenes" / "sloshing_v1.toml"
SCHEMES = ("wcsph", "dfsph")


def tisph(args: list, cwd: Path, limit: float) -> tuple[int, str, float]:
    """`python -m tisph ARGS` in `cwd`: the exit status, the end of its output, its wall time."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    start = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, "-m", "tisph", *map(str, args)], capture_output=True, text=True,
                              timeout=limit, cwd=cwd, env=env)
        code, text = done.returncode, (done.stdout + done.stderr)[-1500:]
    except subprocess.TimeoutExpired:
        code, text = 124, f"stopped after {limit:.0f} s"
    return code, text, time.perf_counter() - start


def summary_of(run: Path) -> dict:
    return json.loads((run / "summary.json").read_text())


def shaken_tank(arch: str, out: Path) -> dict:
    """Step 2: the 0.1 s tank on the CPU and on `arch`, both schemes."""
    from test_vulkan import shaken
    from tisph.analysis.scoring import ks_statistic, read_columns, rms_error

    results = {}
    for scheme in SCHEMES:
        scene = out / f"shaken_{scheme}.toml"
        scene.write_text(shaken(scheme))
        runs, row = {}, {}
        for where in ("cpu", arch):
            run = out / f"shaken_{scheme}_{where}"
            code, text, wall = tisph(["run", scene, "--out", run, "--arch", where, "--force"], out, 300)
            if code:
                row[where] = f"failed ({code}): {text.strip().splitlines()[-1] if text.strip() else ''}"
                continue
            s = summary_of(run)
            row[where] = {"steps": s["steps"], "wall_s": round(s["wall_s"], 3), "process_s": round(wall, 1),
                          **({"divergence_iterations": s["dfsph"]["divergence_iterations_mean"]} if scheme == "dfsph" else {})}
            runs[where] = read_columns(run / "probes.csv")
        if len(runs) == 2:
            cpu, gpu = runs["cpu"], runs[arch]
            row["against_cpu"] = {p: {"rms": rms_error(gpu[p], cpu[p]), "ks": ks_statistic(gpu[p], cpu[p])}
                                  for p in ("eta", "p_low")}
        results[scheme] = row
        print(f"shaken tank, {scheme}: {json.dumps(row)}", flush=True)
    return results


def bench(arch: str, out: Path, dps: list[float]) -> dict:
    """Step 3: `tisph bench` on `arch`, both schemes."""
    results = {}
    for scheme in SCHEMES:
        target = out / f"bench_{scheme}.json"
        code, text, _ = tisph(["bench", "--arch", arch, "--dp", *dps, "--steps", 100, "--json", target,
                               "--set", f"time.scheme={scheme}"], out, 240)
        results[scheme] = json.loads(target.read_text()) if code == 0 and target.exists() else f"failed ({code}): {text[-300:]}"
        print(f"bench, {scheme}, dp {dps}: {text.strip()[-600:] if code == 0 else results[scheme]}", flush=True)
    return results


def kept_cpu_run(scheme: str, dp: float) -> Path | None:
    """The chart's CPU run of `scheme` at `dp` with the default models (benchmarks/scheme_accuracy.py)."""
    from benchmarks.scheme_accuracy import chart_ladder

    for run in chart_ladder(scheme):
        if abs(summary_of(run)["dp"] - dp) < 1e-12:
            return run
    return None


def variation_1(arch: str, out: Path, dp: float, t_end: float) -> dict:
    """Step 4: variation 1 on `arch`, both schemes, against the chart's CPU runs."""
    from tisph.analysis.convergence import difference_rms
    from tisph.analysis.scoring import ks_statistic, read_columns

    results = {}
    for scheme in SCHEMES:
        run = out / f"v1_{scheme}"
        code, text, _ = tisph(["run", SCENE, "--out", run, "--arch", arch, "--dp", dp, "--t-end", t_end, "--force",
                               "--set", f"time.scheme={scheme}", "--set", "output.snapshot_interval=0"], out, 360)
        if code:
            results[scheme] = f"failed ({code}): {text[-300:]}"
        else:
            s, row = summary_of(run), {}
            row.update(steps=s["steps"], wall_s=round(s["wall_s"], 2), sim_per_wall=round(s["t_end"] / s["wall_s"], 4))
            kept = kept_cpu_run(scheme, dp)
            if kept is not None:
                gpu, cpu = read_columns(run / "probes.csv"), read_columns(kept / "probes.csv")
                window = (0.0, min(t_end, float(cpu["t"][-1])))
                n = min(len(gpu["eta"]), int(((cpu["t"] >= window[0]) & (cpu["t"] <= window[1])).sum()))
                row["cpu_run"] = str(kept.relative_to(ROOT))
                row["cpu_wall_s_0_3s_2_core_vm"] = round(summary_of(kept)["wall_s"], 1)
                row["eta_rms_against_cpu_m"] = difference_rms(gpu["t"], gpu["eta"], cpu["t"], cpu["eta"], window)
                row["eta_ks_against_cpu"] = ks_statistic(gpu["eta"][:n], cpu["eta"][:n])
            results[scheme] = row
        print(f"variation 1, {scheme}, dp {dp:g}, 0-{t_end:g} s on {arch}: {json.dumps(results[scheme])}", flush=True)
    return results


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default="cuda")
    ap.add_argument("--out", type=Path, default=Path(os.environ.get("OUT", "runs/device_check")))
    ap.add_argument("--work", type=Path, default=Path("/tmp/tisph_device_check"), help="where the runs go")
    ap.add_argument("--quick", action="store_true", help="small sizes: a dry run of the steps")
    args = ap.parse_args()
    out, work = args.out.resolve(), args.work.resolve()
    for folder in (out, work):
        folder.mkdir(parents=True, exist_ok=True)
    report = {"arch": args.arch, "quick": args.quick}
    code, text, _ = tisph(["doctor"], work, 120)
    report["doctor"] = text
    print(text, flush=True)
    steps = (("shaken_tank", lambda: shaken_tank(args.arch, work)),
             ("bench", lambda: bench(args.arch, work, [0.02] if args.quick else [0.008, 0.004])),
             ("variation_1", lambda: variation_1(args.arch, work, 0.02 if args.quick else 0.008,
                                                 0.3 if args.quick else 3.0)))
    for name, step in steps:
        start = time.perf_counter()
        try:
            report[name] = step()
        except Exception as error:  # a step's failure is a result: the next step still runs
            report[name] = f"{type(error).__name__}: {error}"
            print(f"{name}: {report[name]}", flush=True)
        print(f"[{name}: {time.perf_counter() - start:.0f} s]", flush=True)
        (out / "device_check.json").write_text(json.dumps(report, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
