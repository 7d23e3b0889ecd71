"""Issue 21's model verdicts at dp = 0.008 m: what a turbulence model changes, against what refining changes.

    python benchmarks/model_effects.py collect SCENE MODEL RUN_DIR   # keep a run's probes.csv and summary.json
    python benchmarks/model_effects.py report                        # the tables and figures of docs/validation.md

Kept runs live in docs/data/models/SCENE/MODEL/ (MODEL: none, laminar, sps, mixing_length, or MODEL_twin: the
same settings run by code that sums in another order, the round-off floor; the no-model run
of a scene on the convergence ladder is the ladder's dp = 0.008 run, docs/data/convergence/SCENE/dp_0.008,
and MODEL none is kept only for the scenes that have none there).
For each scene the report gives the RMS difference of each model's run from the no-model run
(and from the laminar-viscosity run without a model, where one is kept), for the wave probe and the wall pressures' 0.05 s running means (p~: without their acoustic
noise), over 0-3 s and 0-6 s. Beside it stands the yardstick: the same difference between
the no-model runs at dp = 0.01 and 0.008, what one refinement step changes. A model whose
effect is below that is not resolved from the discretisation error at this dp.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.convergence import SMOOTH_ROWS, keep, running_mean  # noqa: E402
from tisph.analysis.convergence import difference_rms  # noqa: E402
from tisph.analysis.scoring import read_columns  # noqa: E402

DATA = ROOT / "docs" / "data" / "models"
LADDER = ROOT / "docs" / "data" / "convergence"
WINDOWS = ((0.0, 3.0), (0.0, 6.0))
PROBES = ("eta", "p_wall~", "p_low~")
LABELS = {"none": "no model (artificial viscosity)", "laminar": "laminar viscosity alone (nu = 1e-6)",
          "sps": "SPS (laminar + SPS)", "mixing_length": "mixing length (laminar + mixing length)"}


def collect(scene: str, model: str, run: Path) -> None:
    summary = json.loads((run / "summary.json").read_text())
    if summary["status"] != "ok":
        raise SystemExit(f"{run}: status {summary['status']}, not kept")
    keep(run, DATA / scene / model, summary)


def model_runs(scene: str) -> list[Path]:
    """The scene's kept runs with a model (laminar viscosity counts), not the no-model one nor the
    round-off twins (MODEL_twin: MODEL's settings, run by code that sums in another order)."""
    return sorted(p for p in (DATA / scene).glob("*") if (p / "probes.csv").exists() and p.name != "none"
                  and not p.name.endswith("_twin"))


def no_model_run(scene: str) -> Path:
    """The scene's no-model run at dp = 0.008: the ladder's where the scene has one."""
    ladder = LADDER / scene / "dp_0.008"
    return ladder if ladder.exists() else DATA / scene / "none"


def columns(case: Path) -> dict:
    cols = read_columns(case / "probes.csv")
    for k in ("p_wall", "p_low"):
        cols[k + "~"] = running_mean(cols[k], SMOOTH_ROWS)
    return cols


def report_scene(scene: str) -> list[str]:
    reference = columns(no_model_run(scene))
    models = {case.name: columns(case) for case in model_runs(scene)}
    rows = []
    if (LADDER / scene / "dp_0.01").exists():
        rows.append(("refining dp 0.01 -> 0.008, no model (the yardstick)", columns(LADDER / scene / "dp_0.01"),
                     reference))
    rows += [(f"{LABELS.get(name, name)} against no model", cols, reference) for name, cols in models.items()]
    if "laminar" in models:  # the thesis' pairings change the viscosity too: what the model adds to it
        rows += [(f"{LABELS.get(name, name)} against laminar viscosity alone", cols, models["laminar"])
                 for name, cols in models.items() if name != "laminar"]
    for twin in sorted((DATA / scene).glob("*_twin")):  # the floor below which no difference means anything
        name = twin.name[:-len("_twin")]
        if name in models:
            rows.append((f"{LABELS.get(name, name)}, its sums in another order (the round-off floor)", columns(twin),
                         models[name]))
    head = " | ".join(f"{p} {w[0]:g}-{w[1]:g} s" for p in PROBES for w in WINDOWS)
    lines = [f"### {scene}: RMS differences at dp = 0.008 m", "",
             f"| run | {head} |", "| --- |" + " --- |" * (len(PROBES) * len(WINDOWS))]
    for label, cols, reference in rows:
        cells = []
        for p in PROBES:
            unit, scale = ("mm", 1e3) if p == "eta" else ("Pa", 1.0)
            for w in WINDOWS:
                e = difference_rms(cols["t"], cols[p], reference["t"], reference[p], w) * scale
                cells.append("n/a" if e != e else f"{e:.1f} {unit}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines + [""] + against_finest(scene, models)


def against_finest(scene: str, models: dict) -> list[str]:
    """Where the scene's ladder has a run finer than dp = 0.008 (over a shorter window): each
    dp = 0.008 run's RMS difference from it, beside the no-model runs at 0.01 and 0.008.  A
    model that brings the 0.008 run closer to the finer one does what refining does."""
    finer = sorted((p for p in (LADDER / scene).glob("dp_*") if float(p.name[3:]) < 0.008),
                   key=lambda p: float(p.name[3:]))
    if not finer:
        return []
    ref = columns(finer[0])
    window = (0.0, float(json.loads((finer[0] / "summary.json").read_text())["t_end"]))
    rows = [(f"no model, dp {dp}", columns(LADDER / scene / f"dp_{dp}")) for dp in ("0.01", "0.008")]
    rows += [(f"{LABELS.get(name, name)}, dp 0.008", cols) for name, cols in models.items()]
    head = " | ".join(PROBES)
    lines = [f"### {scene}: against the finest run (no model, {finer[0].name.replace('_', ' ')}), "
             f"t in [{window[0]:g}, {window[1]:g}] s", "", f"| run | {head} |", "| --- |" + " --- |" * len(PROBES)]
    for label, cols in rows:
        cells = []
        for p in PROBES:
            unit, scale = ("mm", 1e3) if p == "eta" else ("Pa", 1.0)
            cells.append(f"{difference_rms(cols['t'], cols[p], ref['t'], ref[p], window) * scale:.1f} {unit}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines + [""]


def figure(scene: str) -> Path:
    """eta and p_low~ of every run of the scene at dp = 0.008 m, and the dp = 0.01 no-model run."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {"no model, dp 0.01": columns(LADDER / scene / "dp_0.01")} if (LADDER / scene / "dp_0.01").exists() else {}
    runs["no model, dp 0.008"] = columns(no_model_run(scene))
    for case in model_runs(scene):
        runs[f"{case.name}, dp 0.008"] = columns(case)
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.2), sharex=True)
    for ax, (probe, unit, scale) in zip(axes, (("eta", "mm", 1e3), ("p_low~", "kPa", 1e-3))):
        for label, cols in runs.items():
            ax.plot(cols["t"], scale * cols[probe], lw=0.9, label=label, ls=":" if "0.01" in label else "-")
        ax.set_ylabel(f"{probe} ({unit})")
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=2, fontsize=8, loc="upper left")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{scene}: turbulence models at dp = 0.008 m (benchmarks/model_effects.py)")
    fig.tight_layout()
    out = ROOT / "docs" / "figures" / f"models_{scene}.png"
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def main(argv: list[str]) -> int:
    if argv[:1] == ["collect"] and len(argv) == 4:
        collect(argv[1], argv[2], Path(argv[3]))
    elif argv == ["report"]:
        for scene in sorted(p.name for p in DATA.glob("*") if p.is_dir()):  # the scenes with a run kept
            if not model_runs(scene):
                continue  # a no-model run only (for the thesis' figures): nothing to compare
            print("\n".join(report_scene(scene)))
            print(f"figure: {figure(scene).relative_to(ROOT)}\n")
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
