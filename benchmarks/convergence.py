"""Issue 21's self-convergence ladder: tables and figures from the runs kept in docs/data/convergence.

    python benchmarks/convergence.py collect SWEEP_DIR SCENE   # copy a sweep's cases in (probes, summary)
    python benchmarks/convergence.py report                    # tables (into docs/convergence.md) and figures

Each case is docs/data/convergence/SCENE/dp_DP/{probes.csv,summary.json}. The report compares
every run with the finest of its scene (`tisph.analysis.convergence`), over 0-3 s and 0-6 s,
for the wave probe and both pressure probes (and the pressures' 0.05 s running means, p~,
apart from their acoustic noise), and writes docs/figures/convergence_SCENE.png.
"""
import json
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "docs" / "data" / "convergence"
WINDOWS = ((0.0, 3.0), (0.0, 6.0))
TOLERANCE = {("eta", 3.0): 0.002, ("eta", 6.0): 0.005}  # m: the "converged" wave
BEGIN, END = "<!-- tables: benchmarks/convergence.py report -->", "<!-- end of tables -->"
SMOOTH_ROWS = 5  # rows of 0.01 s: p~ is the pressure's 0.05 s running mean


def collect(sweep: Path, scene: str) -> None:
    for case in sorted((sweep / "cases").iterdir()):
        if not (case / "summary.json").exists():
            print(f"{case.name}: not finished, left out", file=sys.stderr)
            continue
        summary = json.loads((case / "summary.json").read_text())
        if summary["status"] != "ok":
            print(f"{case.name}: {summary['status']}, left out", file=sys.stderr)
            continue
        keep(case, DATA / scene / f"dp_{summary['dp']:g}", summary)


def keep(run: Path, out: Path, summary: dict) -> None:
    """Copy a finished run's probes.csv and summary.json into `out` (docs/data/...)."""
    out.mkdir(parents=True, exist_ok=True)
    for name in ("probes.csv", "summary.json"):
        shutil.copy(run / name, out / name)
    print(f"{out.relative_to(ROOT)}: t_end {summary['t_end']:.3f} s, {summary['wall_s']:.0f} s stepping")


def load(scene: str) -> dict:
    from tisph.analysis.scoring import read_columns

    runs = {}
    for case in sorted((DATA / scene).glob("dp_*")):
        summary = json.loads((case / "summary.json").read_text())
        runs[summary["dp"]] = (read_columns(case / "probes.csv"), summary)
    return dict(sorted(runs.items(), reverse=True))  # coarse to fine


def report_scene(scene: str) -> list[str]:
    """Per window, every run against the finest run that covers it (the finest may run a
    shorter window: `dp_0.005` over 0-3 s)."""
    from tisph.analysis import convergence as cv

    runs = load(scene)
    probes = [k for k in next(iter(runs.values()))[0] if k not in ("t", "tank_x")]
    for cols, _ in runs.values():  # the pressures without their acoustic noise: 0.05 s running means
        for k in [k for k in probes if k.startswith("p_")]:
            cols[k + "~"] = running_mean(cols[k], SMOOTH_ROWS)
    probes += [k + "~" for k in probes if k.startswith("p_")]
    lines = [f"### {scene}", "",
             "| probe | window | against dp | RMS difference of each coarser dp | fitted order | "
             "Richardson (three finest) | converged from |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    table = []
    for probe in probes:
        unit, scale = ("mm", 1e3) if probe == "eta" else ("Pa", 1.0)
        for w in WINDOWS:
            dps = [d for d, (_, s) in runs.items() if s["t_end"] >= w[1] - 1e-6]
            finest, ref = dps[-1], runs[dps[-1]][0]
            errors = [cv.difference_rms(runs[d][0]["t"], runs[d][0][probe], ref["t"], ref[probe], w) for d in dps[:-1]]
            order = cv.fitted_order(dps[:-1], errors)
            rich, e12, e23 = float("nan"), float("nan"), float("nan")
            if len(dps) >= 3:  # the three finest: differences of neighbours
                a, b, c = dps[-3:]
                e12 = cv.difference_rms(runs[a][0]["t"], runs[a][0][probe], runs[b][0]["t"], runs[b][0][probe], w)
                e23 = cv.difference_rms(runs[b][0]["t"], runs[b][0][probe], ref["t"], ref[probe], w)
                rich = cv.richardson_order((a, b, c), e12, e23)
            tol = TOLERANCE.get((probe, w[1]))
            conv = ""
            if tol:
                at = cv.converged_from(dps[:-1], errors, tol)
                conv = f"{'dp ' + format(at, 'g') + ' m' if at == at else 'not by dp ' + format(dps[-2], 'g')} ({1e3 * tol:g} mm)"
            cells = ", ".join(f"{d:g}: {scale * e:.3g} {unit}" for d, e in zip(dps, errors))
            steps = f"{scale * e12:.3g}, then {scale * e23:.3g} {unit}"
            rich_text = f"none ({steps})" if rich != rich else f"{rich:.2f} ({steps})"
            lines.append(f"| {probe} | {w[0]:g}-{w[1]:g} s | {finest:g} | {cells} | {order:.2f} | {rich_text} | {conv} |")
            table.append({"probe": probe, "t0": w[0], "t1": w[1], "against": finest,
                          "rms": {f"{d:g}": e for d, e in zip(dps, errors)}, "fitted_order": order, "richardson": rich})
    lines += ["", "| dp | particles | simulated s | steps | stepping s | M particle-steps/s |",
              "| --- | --- | --- | --- | --- | --- |"]
    for d, (_, s) in runs.items():
        n = s["particles_fluid"] + s["particles_boundary"]
        lines.append(f"| {d:g} | {n} | {s['t_end']:.0f} | {s['steps']} | {s['wall_s']:.0f} | "
                     f"{s['particle_steps_per_s'] / 1e6:.2f} |")
    (DATA / f"{scene}_errors.json").write_text(json.dumps(table, indent=1) + "\n")
    figure(scene, runs, [p for p in probes if not p.endswith("~")])
    return lines + [""]


def running_mean(y, rows: int):
    """The mean of `rows` consecutive values, centred (the ends: over what there is)."""
    y = np.asarray(y, float)
    kernel = np.ones(rows)
    return np.convolve(y, kernel, "same") / np.convolve(np.ones_like(y), kernel, "same")


def figure(scene: str, runs: dict, probes: list[str]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(probes), 1, figsize=(9, 2.6 * len(probes)), sharex=True)
    for ax, probe in zip(np.atleast_1d(axes), probes):
        scale = 1e3 if probe == "eta" else 1e-3
        for d, (cols, _) in runs.items():
            ax.plot(cols["t"], scale * cols[probe], lw=0.9, label=f"dp {d:g} m")
        ax.set_ylabel(f"{probe} ({'mm' if probe == 'eta' else 'kPa'})")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(ncol=len(runs), fontsize=8, loc="upper left")
    np.atleast_1d(axes)[-1].set_xlabel("t (s)")
    fig.suptitle(f"{scene}: the dp ladder (benchmarks/convergence.py)")
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "figures" / f"convergence_{scene}.png", dpi=90)
    plt.close(fig)


def main(argv) -> int:
    if argv[:1] == ["collect"] and len(argv) == 3:
        collect(Path(argv[1]), argv[2])
        return 0
    if argv == ["report"]:
        lines = []
        for scene in sorted(p.name for p in DATA.iterdir() if p.is_dir()):
            lines += report_scene(scene)
        print("\n".join(lines))
        page = ROOT / "docs" / "convergence.md"  # the tables between its markers are this output
        text = page.read_text()
        head, rest = text.split(BEGIN, 1)
        page.write_text(head + BEGIN + "\n" + "\n".join(lines) + "\n" + END + rest.split(END, 1)[1])
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
