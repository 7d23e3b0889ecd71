"""Issue 19's accuracy table: DFSPH against a fine WCSPH run, 0-6 s, both variation-1 scenes.

    python benchmarks/scheme_accuracy.py collect SWEEP_DIR SCENE   # keep a finished DFSPH sweep in docs/data/dfsph/SCENE
    python benchmarks/scheme_accuracy.py report                    # the table of docs/dfsph.md
    python benchmarks/scheme_accuracy.py fine                      # both ladders against both dp = 0.005 runs, 0-3 s

For each scene (variation 1 with and without the baffle) the reference is the WCSPH ladder's
dp = 0.008 run (docs/data/convergence/SCENE/dp_0.008, 0-6 s).  Every kept DFSPH case and
every coarser WCSPH ladder run is scored on the wave probe `eta` and the wall pressure
`p_low`: RMS difference from the reference over 0-6 s, and p_low's row-to-row change (its
acoustic noise).  The wall time is each run's stepping (summary.json's wall_s); the WCSPH
ladder's ran with the cores shared (docs/convergence.md), so its times are no speed figures.

`fine` scores the chart's runs of each scheme (Wendland, artificial viscosity, f64; 0-3 s,
docs/data/chart) against both dp = 0.005 runs: WCSPH's (the chart's reference) and DFSPH's
(docs/data/dfsph_fine: `tisph run scenes/sloshing_v1.toml --dp 0.005 --t-end 3 --set
time.scheme=dfsph --set output.snapshot_interval=0`, its probes.csv and summary.json kept).
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.convergence import keep  # noqa: E402
from benchmarks.speed_accuracy import collect_or_report, row_to_row  # noqa: E402
from tisph.analysis import scoring  # noqa: E402
from tisph.analysis.convergence import difference_rms  # noqa: E402

DATA = ROOT / "docs" / "data" / "dfsph"
LADDER = ROOT / "docs" / "data" / "convergence"
SCENES = ("sloshing_v1", "sloshing_v1_baffle")
WINDOW = (0.0, 6.0)
CHART = ROOT / "docs" / "data" / "chart"
FINE = {"wcsph": LADDER / "sloshing_v1" / "dp_0.005", "dfsph": ROOT / "docs" / "data" / "dfsph_fine" / "sloshing_v1" / "dp_0.005"}
FINE_WINDOW = (0.0, 3.0)


def collect(sweep: Path, scene: str) -> None:
    rows = [r for r in csv.DictReader((sweep / "sweep.csv").open()) if r["status"] in ("ok", "unstable")]
    for r in rows:
        run = Path(r["dir"])
        keep(run, DATA / scene / f"dp_{float(r['resolution.dp']):g}", json.loads((run / "summary.json").read_text()))


def score(run: Path, ref: dict) -> dict:
    summary = json.loads((run / "summary.json").read_text())
    cols = scoring.read_columns(run / "probes.csv")
    return {"scheme": summary.get("scheme", "wcsph"), "dp": float(summary["dp"]), "status": summary["status"],
            "wall_s": float(summary["wall_s"]), "steps": int(summary["steps"]),
            "eta": difference_rms(cols["t"], cols["eta"], ref["t"], ref["eta"], WINDOW),
            "p_low": difference_rms(cols["t"], cols["p_low"], ref["t"], ref["p_low"], WINDOW),
            "noise": row_to_row(cols["t"], cols["p_low"], WINDOW)}


def report() -> None:
    print("| scene | scheme | dp (m) | steps | wall (s) | eta RMS against WCSPH dp 0.008, 0-6 s (mm) | "
          "p_low RMS against it (Pa) | p_low row to row (Pa) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for scene in SCENES:
        ref_dir = LADDER / scene / "dp_0.008"
        ref = scoring.read_columns(ref_dir / "probes.csv")
        runs = sorted(LADDER.glob(f"{scene}/dp_*"), key=lambda p: -float(p.name[3:]))
        runs = [p for p in runs if float(p.name[3:]) > 0.008] + sorted((DATA / scene).glob("dp_*"),
                                                                      key=lambda p: -float(p.name[3:]))
        rows = [score(p, ref) for p in runs]
        ref_noise = row_to_row(ref["t"], ref["p_low"], WINDOW)
        print(f"| {scene} | wcsph (reference) | 0.008 | | | 0 | 0 | {ref_noise:.0f} |")
        for r in rows:
            print(f"| {scene} | {r['scheme']} | {r['dp']:g} | {r['steps']:,} | {r['wall_s']:.0f} | "
                  f"{r['eta'] * 1e3:.2f} | {r['p_low']:.0f} | {r['noise']:.0f} |")


def chart_ladder(scheme: str) -> list[Path]:
    """The chart's kept runs of `scheme` with the default models (Wendland, Tait and symplectic
    under WCSPH, artificial viscosity, no turbulence, f64), coarse to fine."""
    runs = []
    for summary_path in CHART.glob("*/cases/*/summary.json"):
        summary = json.loads(summary_path.read_text())
        s = summary["settings"]
        if (s.get("time.scheme", "wcsph") == scheme and s["physics.kernel"] == "wendland"
                and s["physics.viscosity"] == "artificial" and s["physics.turbulence"] == "none"
                and summary["precision"] == "f64"
                and (scheme == "dfsph" or (s["physics.eos"], s["time.integrator"]) == ("tait", "symplectic"))):
            runs.append(summary_path.parent)
    return sorted(runs, key=lambda p: -json.loads((p / "summary.json").read_text())["dp"])


def fine() -> None:
    refs = {scheme: scoring.read_columns(path / "probes.csv") for scheme, path in FINE.items()}
    a, b = refs["dfsph"], refs["wcsph"]
    print(f"DFSPH's dp = 0.005 run against WCSPH's, 0-3 s: eta "
          f"{difference_rms(a['t'], a['eta'], b['t'], b['eta'], FINE_WINDOW) * 1e3:.2f} mm, p_low "
          f"{difference_rms(a['t'], a['p_low'], b['t'], b['p_low'], FINE_WINDOW):.0f} Pa; p_low row to row "
          f"{row_to_row(a['t'], a['p_low'], FINE_WINDOW):.0f} Pa (DFSPH), {row_to_row(b['t'], b['p_low'], FINE_WINDOW):.0f} Pa (WCSPH)")
    print("| scheme | dp (m) | eta RMS against WCSPH dp 0.005, 0-3 s (mm) | against DFSPH dp 0.005 (mm) |")
    print("| --- | --- | --- | --- |")
    for scheme in ("wcsph", "dfsph"):
        for run in chart_ladder(scheme):
            cols = scoring.read_columns(run / "probes.csv")
            dp = json.loads((run / "summary.json").read_text())["dp"]
            print(f"| {scheme} | {dp:g} | " + " | ".join(
                f"{difference_rms(cols['t'], cols['eta'], r['t'], r['eta'], FINE_WINDOW) * 1e3:.2f}"
                for r in (refs["wcsph"], refs["dfsph"])) + " |")


def main(argv: list[str]) -> int:
    if argv == ["fine"]:
        fine()
        return 0
    return collect_or_report(argv, __doc__, collect, report)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
