"""Issues 19 and 21's speed-accuracy chart: measured wall time against error, for every setting tisph has.

    python benchmarks/speed_accuracy.py collect SWEEP_DIR NAME   # keep a finished sweep in docs/data/chart/NAME
    python benchmarks/speed_accuracy.py report                   # the table and the two charts of docs/benchmarks.md

A kept sweep is its `sweep.csv` and, per case, `cases/ID/probes.csv` and `summary.json`
(docs/data/chart/NAME/).  The report scores every kept case of variation 1 on the wave probe
`eta` twice:
- against the finest run, the convergence ladder's dp = 0.005 (no model, 0-3 s;
  docs/data/convergence/sloshing_v1/dp_0.005), RMS over its window;
- against the linear solution over its window (`tisph.analysis.scoring.linear_reference`).
x is each case's measured wall time of the stepping (`summary.json`'s wall_s: compilation
excluded), so the sweeps must run one case at a time with nothing else on the machine
(docs/benchmarks.md says when they did).  Each setting (kernel, EOS, integrator, viscosity
and model, precision) is one group, its points the dp ladder; the Pareto front answers
"which settings for this budget".
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.convergence import keep  # noqa: E402
from tisph.analysis import plots, scoring  # noqa: E402
from tisph.analysis.convergence import difference_rms  # noqa: E402
from tisph.config import Probe  # noqa: E402

DATA = ROOT / "docs" / "data" / "chart"
FINEST = ROOT / "docs" / "data" / "convergence" / "sloshing_v1" / "dp_0.005"
FIGURES = ROOT / "docs" / "figures"


def collect(sweep: Path, name: str) -> None:
    out = DATA / name
    rows = list(csv.DictReader((sweep / "sweep.csv").open()))
    done = [r for r in rows if r["status"] in ("ok", "unstable")]
    if not done:
        raise SystemExit(f"{sweep}: no finished case")
    for r in done:
        run = Path(r["dir"])
        keep(run, out / "cases" / r["case"], json.loads((run / "summary.json").read_text()))
    with (out / "sweep.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows({**r, "dir": f"cases/{r['case']}"} for r in done)
    print(f"{out.relative_to(ROOT)}: {len(done)} of {len(rows)} cases")


def setting(s: dict, precision: str) -> str:
    """The group a case belongs to: everything but dp (under DFSPH the EOS and the integrator
    do not apply)."""
    model = s["physics.viscosity"] if s["physics.turbulence"] == "none" else f"laminar+{s['physics.turbulence']}"
    if s.get("time.scheme") == "dfsph":
        return f"dfsph, {s['physics.kernel']}, {model}, {precision}"
    return f"{s['physics.kernel']}, {s['physics.eos']}, {s['time.integrator']}, {model}, {precision}"


def cases() -> list[dict]:
    """Every kept case, scored."""
    finest = scoring.read_columns(FINEST / "probes.csv")
    window = (0.0, float(json.loads((FINEST / "summary.json").read_text())["t_end"]))
    out = []
    for summary_path in sorted(DATA.glob("*/cases/*/summary.json")):
        summary = json.loads(summary_path.read_text())
        s = summary["settings"]
        cols = scoring.read_columns(summary_path.parent / "probes.csv")
        ref = scoring.linear_reference(s, Probe("eta", "elevation", 0.05), summary["t_end"],
                                       summary.get("tank_length"), summary.get("still_level"))
        linear = scoring.score(*scoring.finite(cols["t"], cols["eta"]), ref)
        out.append({"sweep": summary_path.parent.parent.parent.name, "setting": setting(s, summary["precision"]),
                    "dp": float(summary["dp"]), "status": summary["status"], "wall_s": float(summary["wall_s"]),
                    "steps": int(summary["steps"]), "particles": summary["particles_fluid"] + summary["particles_boundary"],
                    "finest": difference_rms(cols["t"], cols["eta"], finest["t"], finest["eta"], window),
                    "linear": linear.rms, "linear_t_max": ref.t_max,
                    "p_low": difference_rms(cols["t"], cols["p_low"], finest["t"], finest["p_low"], window),
                    "p_low_noise": row_to_row(cols["t"], cols["p_low"], window)})
    return out


def row_to_row(t, p, window) -> float:
    """RMS of the change of a probe from one output row to the next within `window` (the
    acoustic noise of a wall pressure: at 0.01 s rows the sloshing itself changes p_low by
    tens of Pa)."""
    import numpy as np

    keep = (t >= window[0]) & (t <= window[1])
    return float(np.sqrt(np.mean(np.diff(p[keep]) ** 2)))


def report() -> None:
    rows = cases()
    if not rows:
        raise SystemExit(f"no kept sweeps under {DATA.relative_to(ROOT)}")
    finest_wall = float(json.loads((FINEST / "summary.json").read_text())["wall_s"])
    t_max = rows[0]["linear_t_max"]
    front = set(scoring.pareto_front([r["wall_s"] for r in rows], [r["finest"] for r in rows]))
    finest_rows = scoring.read_columns(FINEST / "probes.csv")
    finest_noise = row_to_row(finest_rows["t"], finest_rows["p_low"], (0.0, 3.0))
    print("| setting | dp (m) | particles | steps | wall (s) | eta RMS against dp 0.005, 0-3 s (mm) | "
          f"eta RMS against linear, 0-{t_max:.2f} s (mm) | p_low RMS against dp 0.005 (Pa) | "
          f"p_low row to row (Pa; dp 0.005: {finest_noise:.0f}) | on the front |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for i, r in sorted(enumerate(rows), key=lambda ir: (ir[1]["setting"], -ir[1]["dp"])):
        print(f"| {r['setting']} | {r['dp']:g} | {r['particles']:,} | {r['steps']:,} | {r['wall_s']:.0f} | "
              f"{r['finest'] * 1e3:.2f} | {r['linear'] * 1e3:.2f} | {r['p_low']:.0f} | {r['p_low_noise']:.0f} | "
              f"{'yes' if i in front else ''} |")
    for key, name, ylabel in (("finest", "speed_accuracy.png", "eta RMS against the dp = 0.005 run, 0-3 s (mm)"),
                              ("linear", "speed_accuracy_linear.png",
                               f"eta RMS against the linear solution, 0-{t_max:.2f} s (mm)")):
        points = [plots.Point(f"dp={r['dp']:g}", r["wall_s"], r[key] * 1e3, r["status"], group=r["setting"])
                  for r in rows]
        if key == "finest":
            points.append(plots.Point("dp=0.005", finest_wall, 0.0, "ok", reference=True))
        path = plots.speed_accuracy_chart(FIGURES / name, points, ylabel,
                                          "variation 1, 0-3 s, CPU (2 cores): WCSPH and DFSPH settings (benchmarks/speed_accuracy.py)")
        print(f"figure: {path.relative_to(ROOT)}")


def collect_or_report(argv: list[str], doc: str, collect, report) -> int:
    """`collect DIR NAME` or `report`, else the usage (`doc`) and exit status 2."""
    if argv[:1] == ["collect"] and len(argv) == 3:
        collect(Path(argv[1]), argv[2])
    elif argv == ["report"]:
        report()
    else:
        print(doc, file=sys.stderr)
        return 2
    return 0


def main(argv: list[str]) -> int:
    return collect_or_report(argv, __doc__, collect, report)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
