"""The thesis' result figures and tables for our solver, from finished sweep or run directories.

    python benchmarks/validation_figures.py /tmp/val --roundoff /tmp/val_roundoff --bench /tmp/val/bench \
        --out docs/figures --tables /tmp/val/tables.md

(docs/validation.md gives the sweeps and benches that fill those directories.)

Every `summary.json` under the given directories (a sweep's `cases/*/`, or a plain
`tisph run --out DIR`) is one run; runs are told apart by their settings (scene, dp,
viscosity, turbulence, precision), not by where they sit. The script draws

- `eta_v1.png`, `eta_v2.png` (thesis Figs. 4.6, 4.7): the `eta` probe with and without
  the baffle, no turbulence model at two resolutions and SPS / mixing length, with the
  linear solution over its trustworthy window (no-baffle scenes only);
- `eta_linear_v1.png`: variation 1 without baffle against the linear solution, early window;
- `p_wall.png` (thesis Fig. 4.8): the `p_wall` probe with and without the baffle;
- `f32_f64.png`: the `eta` and `p_wall` difference between an f32 and an f64 run;
- `speed_accuracy_v1.png`: variation 1 without baffle, error against the linear solution
  against cost (`tisph.analysis.plots.speed_accuracy_chart`; steps x the bench's ms/step where
  `--bench` has the setting),

and writes the markdown tables quoted in docs/benchmarks.md (`--tables`). Scores
come from `tisph.analysis.scoring` (RMS, peak, KS on common times).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tisph.analysis import plots, scoring  # noqa: E402
from tisph.config import Probe  # noqa: E402

SCENES = ("sloshing_v1", "sloshing_v1_baffle", "sloshing_v2", "sloshing_v2_baffle")
TITLE = {"sloshing_v1": "variation 1, no baffle", "sloshing_v1_baffle": "variation 1, baffle",
         "sloshing_v2": "variation 2, no baffle", "sloshing_v2_baffle": "variation 2, baffle"}
MODEL_WORDS = {"none": "no model", "sps": "SPS", "mixing_length": "mixing length"}


@dataclass
class Run:
    dir: Path
    summary: dict
    cols: dict

    @property
    def s(self) -> dict:
        return self.summary["settings"]

    @property
    def scene(self) -> str:
        return self.summary["scene"]

    @property
    def dp(self) -> float:
        return float(self.summary["dp"])

    @property
    def turbulence(self) -> str:
        return self.s.get("physics.turbulence", "none")

    @property
    def viscosity(self) -> str:
        return self.s["physics.viscosity"]

    @property
    def precision(self) -> str:
        return self.summary["precision"]

    @property
    def particles(self) -> int:
        return int(self.summary["particles_fluid"] + self.summary["particles_boundary"])

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "ok"

    def model(self) -> str:
        words = MODEL_WORDS.get(self.turbulence, self.turbulence)
        visc = "artificial, alpha = %g" % self.s["physics.alpha"] if self.viscosity == "artificial" \
            else "laminar, nu = %g" % self.s["physics.nu"]
        return f"{words} ({visc})"

    def label(self) -> str:
        return f"{MODEL_WORDS.get(self.turbulence, self.turbulence)}, dp={self.dp:g} ({self.particles:,} part.)"

    def series(self, column: str):
        return scoring.finite(self.cols["t"], self.cols[column])


def find_runs(dirs: list[Path]) -> list[Run]:
    runs = []
    for d in dirs:
        for path in sorted(Path(d).rglob("summary.json")):
            summary = json.loads(path.read_text())
            probes = path.parent / "probes.csv"
            if "settings" not in summary or not probes.exists() or summary["status"] not in ("ok", "unstable"):
                continue  # not a run, or one stopped before its end
            if path.parent.name.endswith("_twin"):
                continue  # a round-off twin of a run kept beside it (benchmarks/model_effects.py)
            runs.append(Run(path.parent, summary, scoring.read_columns(probes)))
    return runs


def read_bench(dirs: list[Path]) -> dict:
    """`tisph bench --json` files: {(dp, viscosity, turbulence, precision): [ms per step, ...]} (variation 1)."""
    out: dict = {}
    for d in dirs:
        for path in sorted(Path(d).rglob("*.json")):
            try:
                results = json.loads(path.read_text()).get("results", [])
            except (ValueError, AttributeError):
                continue
            for r in results:
                if r.get("scene") != "sloshing_v1":
                    continue
                m = r["models"]
                key = (round(r["dp"], 6), m["physics.viscosity"], m["physics.turbulence"], r["precision"])
                out.setdefault(key, []).append(r)
    return out


def bench_ms(bench: dict, run: "Run") -> float | None:
    """Median ms per step of the bench entries with the run's settings (None where there are none)."""
    got = bench.get((round(run.dp, 6), run.viscosity, run.turbulence, run.precision))
    return float(np.median([r["step_ms"] for r in got])) if got else None


def pick(runs: list[Run], scene: str, dp: float, turbulence: str = "none", precision: str = "f64") -> Run | None:
    """The matching run that simulated longest (None where there is none).  "none" is the
    thesis' no-model run, on artificial viscosity: a laminar run without a model is not it."""
    mine = [r for r in runs if r.scene == scene and math.isclose(r.dp, dp) and r.turbulence == turbulence
            and r.precision == precision and (turbulence != "none" or r.viscosity == "artificial")]
    return max(mine, key=lambda r: r.summary["t_end"]) if mine else None


def as_reference(run: Run, column: str) -> scoring.Reference:
    t, y = run.series(column)
    return scoring.Reference(run.label(), t, y)


def compare(a: Run, b: Run, column: str, window=None) -> scoring.Score:
    """a's series scored against b's on their common times."""
    return scoring.score(*a.series(column), as_reference(b, column), window)


def linear_ref(run: Run) -> scoring.Reference | None:
    """The linear solution at the eta probe over its window, for the tank as built (no-baffle scenes)."""
    if run.s["baffle.enabled"] or run.s["motion.type"] != "sinusoid":  # as scoring.linear_unsupported
        return None
    probe = Probe("eta", "elevation", 0.05)
    return scoring.linear_reference(run.s, probe, run.summary["t_end"], run.summary.get("tank_length"),
                                    run.summary.get("still_level"))


def figure(width: float, height: float, rows: int = 1, cols: int = 1, sharex: bool = True):
    fig = Figure(figsize=(width, height), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axes


STYLE = {  # (turbulence, resolution rank: 0 coarse, 1 fine) -> line style
    ("none", 0): dict(color="tab:blue", lw=1.1, ls="-"),
    ("none", 1): dict(color="black", lw=1.0, ls="-"),
    ("sps", 0): dict(color="tab:orange", lw=1.1, ls="-"),
    ("sps", 1): dict(color="tab:red", lw=1.0, ls="-"),
    ("mixing_length", 0): dict(color="tab:green", lw=1.1, ls="--"),
    ("mixing_length", 1): dict(color="tab:olive", lw=1.0, ls="--"),
}


def eta_figure(runs: list[Run], variation: str, dps: list[float], path: Path) -> Path | None:
    scenes = [f"sloshing_{variation}", f"sloshing_{variation}_baffle"]
    fig, axes = figure(10.0, 7.2, rows=2)
    drew = False
    for ax, scene in zip(axes[:, 0], scenes):
        first = None
        for turb in ("none", "sps", "mixing_length"):
            for rank, dp in enumerate(dps):
                r = pick(runs, scene, dp, turb)
                if r is None:
                    continue
                first = first or r
                t, y = r.series("eta")
                tag = "" if r.ok else f" ({r.summary['status']})"
                ax.plot(t, y * 1000.0, label=r.label() + tag, **STYLE[(turb, rank)])
                drew = True
        if first is not None:
            ref = linear_ref(first)
            if ref is not None:
                tl = np.linspace(0.0, ref.t_max, 800)
                ax.plot(tl, ref.values(tl) * 1000.0, color="0.35", lw=2.2, alpha=0.6, zorder=1,
                        label=f"linear solution (window t < {ref.t_max:.2f} s)")
                ax.axvspan(0.0, ref.t_max, color="0.85", alpha=0.35, lw=0)
        ax.set_title(f"{TITLE[scene]}: wave elevation at x = 0.05 m (tank frame)", fontsize=10)
        ax.set_ylabel("eta (mm)")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left", ncol=2)
    axes[-1, 0].set_xlabel("t (s)")
    if not drew:
        return None
    fig.savefig(path)
    return path


def eta_linear_figure(runs: list[Run], dps: list[float], path: Path) -> Path | None:
    """Variation 1 without baffle in the linear window, with each run's RMS error."""
    base = [pick(runs, "sloshing_v1", dp, turb) for turb in ("none", "sps", "mixing_length") for dp in dps]
    base = [r for r in base if r is not None]
    if not base:
        return None
    ref = linear_ref(base[0])
    fig, axes = figure(10.0, 6.4, rows=2)
    top, bot = axes[0, 0], axes[1, 0]
    tl = np.linspace(0.0, ref.t_max, 800)
    top.plot(tl, ref.values(tl) * 1000.0, color="0.35", lw=2.4, alpha=0.6, label="linear solution")
    for r in base:
        rank = [i for i, dp in enumerate(dps) if math.isclose(dp, r.dp)][0]
        t, y = r.series("eta")
        keep = t <= ref.t_max
        sc = scoring.score(t, y, ref)
        style = STYLE[(r.turbulence, rank)]
        top.plot(t[keep], y[keep] * 1000.0, label=f"{r.label()}: RMS {sc.rms * 1000:.2f} mm", **style)
        bot.plot(t[keep], (y[keep] - ref.values(t[keep])) * 1000.0, **style)
    top.set_title(f"variation 1, no baffle: eta at x = 0.05 m against the linear solution, "
                  f"t < {ref.t_max:.2f} s (k1 |eta| < {scoring.LINEAR_MAX_STEEPNESS})", fontsize=10)
    top.set_ylabel("eta (mm)")
    bot.set_ylabel("run - linear (mm)")
    bot.set_xlabel("t (s)")
    for ax in (top, bot):
        ax.grid(True, alpha=0.3)
    top.legend(fontsize=7, loc="upper left", ncol=2)
    fig.savefig(path)
    return path


def smooth(t: np.ndarray, y: np.ndarray, width: float) -> np.ndarray:
    """Centred running mean over `width` seconds (the probe rows are about evenly spaced)."""
    n = max(1, int(round(width / np.median(np.diff(t)))))
    if n < 2:
        return y
    k = np.ones(n) / n
    pad = np.pad(y, (n // 2, n - 1 - n // 2), mode="edge")
    return np.convolve(pad, k, mode="valid")


def pressure_figure(runs: list[Run], dp: float, path: Path, width: float = 0.05) -> Path | None:
    fig, axes = figure(10.0, 7.2, rows=2, sharex=False)
    drew = False
    for ax, var in zip(axes[:, 0], ("v1", "v2")):
        for scene, colors in ((f"sloshing_{var}", ("tab:blue", "tab:cyan")),
                              (f"sloshing_{var}_baffle", ("tab:red", "tab:orange"))):
            for turb, color, ls in (("none", colors[0], "-"), ("sps", colors[1], "--")):
                r = pick(runs, scene, dp, turb)
                if r is None:
                    continue
                t, p = r.series("p_wall")
                ax.plot(t, p / 1000.0, color=color, lw=0.4, alpha=0.25)
                ax.plot(t, smooth(t, p, width) / 1000.0, color=color, lw=1.2, ls=ls,
                        label=f"{'baffle' if 'baffle' in scene else 'no baffle'}, "
                              f"{MODEL_WORDS[turb]}")
                drew = True
        depth = 0.6 if var == "v1" else 0.5
        ax.axhline(1000 * 9.81 * (depth - 0.4) / 1000.0, color="0.4", lw=0.8, ls=":",
                   label="hydrostatic at rest")
        ax.set_title(f"variation {var[1]}: left-wall pressure 0.4 m above the bottom, dp = {dp:g} "
                     f"(thin: raw rows, thick: {width * 1000:.0f} ms running mean)", fontsize=10)
        ax.set_ylabel("p (kPa, gauge)")
        ax.set_xlabel("t (s)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", ncol=3)
    if not drew:
        return None
    fig.savefig(path)
    return path


def precision_figure(runs: list[Run], scene: str, dp: float, path: Path) -> Path | None:
    a, b = pick(runs, scene, dp, precision="f32"), pick(runs, scene, dp, precision="f64")
    if a is None or b is None:
        return None
    t_end = min(a.summary["t_end"], b.summary["t_end"])
    fig, axes = figure(10.0, 5.6, rows=2)
    for ax, col, unit, k in ((axes[0, 0], "eta", "mm", 1000.0), (axes[1, 0], "p_wall", "kPa", 1e-3)):
        ta, ya = a.series(col)
        tb, yb = b.series(col)
        keep = tb <= t_end
        ax.plot(tb[keep], yb[keep] * k, color="black", lw=1.0, label="f64")
        ax.plot(ta, ya * k, color="tab:orange", lw=1.0, ls="--", label="f32")
        yi = np.interp(ta, tb, yb)
        ax2 = ax.twinx()
        ax2.plot(ta, (ya - yi) * k, color="tab:red", lw=0.7, alpha=0.7, label="f32 - f64 (right axis)")
        ax2.set_ylabel(f"f32 - f64 ({unit})", color="tab:red", fontsize=8)
        ax.set_ylabel(f"{col} ({unit})")
        ax.grid(True, alpha=0.3)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left", ncol=3)
    axes[0, 0].set_title(f"{TITLE[scene]}, dp = {dp:g}, no model: f32 against f64", fontsize=10)
    axes[1, 0].set_xlabel("t (s)")
    fig.savefig(path)
    return path


def speed_accuracy(runs: list[Run], bench: dict, path: Path) -> Path | None:
    """Variation 1 without baffle: each f64 run's eta error against the linear solution in its window,
    against its cost: steps x the bench's ms per step where a bench of its settings exists (the runs'
    own wall times shared a loaded machine unevenly), else its measured wall time."""
    mine = [r for r in runs if r.scene == "sloshing_v1" and r.precision == "f64"]
    if not mine:
        return None
    ref = linear_ref(mine[0])
    points = []
    for r in sorted(mine, key=lambda r: (r.turbulence, -r.dp)):
        ms = bench_ms(bench, r)
        cost = r.summary["steps"] * ms / 1000.0 if ms else r.summary["wall_s"]
        points.append(plots.Point(label=f"dp={r.dp:g}" + ("" if ms else " (measured wall)"), wall_s=cost,
                                  error=scoring.score(*r.series("eta"), ref).rms * 1000.0,
                                  status=r.summary["status"], group=r.model()))
    return plots.speed_accuracy_chart(
        path, points, f"RMS eta error against the linear solution, t < {ref.t_max:.2f} s (mm)",
        f"variation 1, no baffle, to t = {mine[0].summary['t_end']:.0f} s (f64, CPU): "
        f"x = steps x ms/step of the interleaved tisph bench")


# -- tables -------------------------------------------------------------------------------
def fmt_s(x: float) -> str:
    return f"{x:,.0f}" if x >= 100 else f"{x:.1f}"


def tables(runs: list[Run], dps: list[float], roundoff: list[Run], early: tuple[float, float],
           model_dp: float | None = None) -> str:
    """The markdown tables; the turbulence models are compared at `model_dp` (default: the coarse dp)."""
    out = []
    w = out.append
    for var, title in (("v1", "variation 1 (H = 0.6 m, T = 1.3 s)"), ("v2", "variation 2 (H = 0.5 m, T = 1.875 s)")):
        for dp in dps:
            mine = [r for s in (f"sloshing_{var}", f"sloshing_{var}_baffle")
                    for turb in ("none", "mixing_length", "sps") for r in [pick(runs, s, dp, turb)] if r]
            if not mine:
                continue
            w(f"\n**{title}, dp = {dp:g} m** (f64, CPU)\n")
            w("| case | particles (fluid + wall) | bytes/particle | memory (MB) | steps | simulated (s) | "
              "wall (s) | M particle-steps/s | status |")
            w("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
            for r in mine:
                s = r.summary
                case = f"{'Baffle' if 'baffle' in r.scene else 'No baffle'} {var}, {r.model()}"
                w(f"| {case} | {r.particles:,} ({s['particles_fluid']:,} + {s['particles_boundary']:,}) | "
                  f"{s['bytes_per_particle']:.0f} | {s['bytes_per_particle'] * r.particles / 1e6:.2f} | "
                  f"{s['steps']:,} | {s['t_end']:.2f} | {fmt_s(s['wall_s'])} | "
                  f"{s['particle_steps_per_s'] / 1e6:.2f} | {s['status']} |")

    coarse, fine = max(dps), min(dps)
    mdp = model_dp or coarse
    w(f"\n**SPS against mixing length** (dp = {mdp:g}, both with laminar viscosity; whole run)\n")
    w("| scene | KS (eta) | RMS eta difference (mm) | KS (p_wall) | wall SPS (s) | wall mixing length (s) | "
      "mixing length / SPS wall | steps SPS / ML |")
    w("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for scene in SCENES:
        a, b = pick(runs, scene, mdp, "sps"), pick(runs, scene, mdp, "mixing_length")
        if a is None or b is None:
            continue
        se, sp = compare(b, a, "eta"), compare(b, a, "p_wall")
        w(f"| {TITLE[scene]} | {se.ks:.3f} | {se.rms * 1000:.2f} | {sp.ks:.3f} | {a.summary['wall_s']:.0f} | "
          f"{b.summary['wall_s']:.0f} | {b.summary['wall_s'] / a.summary['wall_s']:.2f} | "
          f"{a.summary['steps']:,} / {b.summary['steps']:,} |")

    a, b = pick(runs, "sloshing_v1", coarse, precision="f32"), pick(runs, "sloshing_v1", coarse)
    if a is not None and b is not None:
        win = (0.0, min(a.summary["t_end"], b.summary["t_end"]))
        w(f"\n**f32 against f64** (variation 1, no baffle, dp = {coarse:g}, no model, t in [0, {win[1]:.2f}] s)\n")
        w("| probe | RMS difference | peak difference | KS | correlation |")
        w("| --- | --- | --- | --- | --- |")
        for col, unit, k in (("eta", "mm", 1000.0), ("p_wall", "Pa", 1.0)):
            sc = compare(a, b, col, win)
            w(f"| {col} | {sc.rms * k:.3g} {unit} | {sc.peak * k:.3g} {unit} | {sc.ks:.3f} | {sc.corr:.5f} |")
        w("\n| precision | steps | wall (s) | M particle-steps/s | bytes/particle |")
        w("| --- | --- | --- | --- | --- |")
        for r in (b, a):
            s = r.summary
            w(f"| {r.precision} | {s['steps']:,} (to {s['t_end']:.2f} s) | {s['wall_s']:.0f} | "
              f"{s['particle_steps_per_s'] / 1e6:.2f} | {s['bytes_per_particle']:.0f} |")

    for window in (early, None):
        span = "whole run" if window is None else f"t in [{window[0]:g}, {window[1]:g}] s"
        w(f"\n**eta, {span}**: each model at dp = {mdp:g} against the finest run (no model, dp = {fine:g}; "
          f"for no model at dp = {coarse:g} this is the resolution difference), the models against each other "
          f"and against no model at dp = {mdp:g}, "
          f"and the round-off floor (the same settings, pair forces summed in another order). RMS in mm / KS.\n")
        w("| scene | no model - finest | SPS - finest | mixing length - finest | SPS - no model | "
          "mixing length - no model | SPS - mixing length | round-off |")
        w("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for scene in SCENES:
            n0, n1, nm = pick(runs, scene, coarse), pick(runs, scene, fine), pick(runs, scene, mdp)
            sp, ml = pick(runs, scene, mdp, "sps"), pick(runs, scene, mdp, "mixing_length")
            if n0 is None or n1 is None:
                continue

            def cell(a, b):
                if a is None or b is None:
                    return "-"
                c = compare(a, b, "eta", window)
                return f"{c.rms * 1000:.2f} / {c.ks:.3f}"

            twins = [(r, pick(roundoff, r.scene, r.dp, r.turbulence)) for r in (n0, n1, sp, ml) if r is not None]
            twins = [f"{cell(t, r)} ({MODEL_WORDS[r.turbulence]})" for r, t in twins if t is not None]
            w(f"| {TITLE[scene]} | {cell(n0, n1)} | {cell(sp, n1)} | {cell(ml, n1)} | {cell(sp, nm)} | "
              f"{cell(ml, nm)} | {cell(sp, ml)} | {'; '.join(twins) or '-'} |")

    base = [r for r in (pick(runs, "sloshing_v1", dp, turb) for turb in ("none", "sps", "mixing_length")
                        for dp in dps) if r is not None]
    if base:
        ref = linear_ref(base[0])
        for hi in (ref.t_max, 2.0):
            w(f"\n**Variation 1, no baffle, against the linear solution** (eta, t in [0, {hi:.2f}] s)\n")
            w("| run | RMS (mm) | RMS / peak | peak error (mm) | KS | correlation |")
            w("| --- | --- | --- | --- | --- | --- |")
            for r in base:
                sc = scoring.score(*r.series("eta"), ref, (0.0, hi))
                w(f"| {r.model()}, dp = {r.dp:g} | {sc.rms * 1000:.2f} | {sc.rms_rel:.3f} | {sc.peak * 1000:.2f} | "
                  f"{sc.ks:.3f} | {sc.corr:.4f} |")
    return "\n".join(out) + "\n"


def bench_table(bench: dict) -> str:
    """The bench's cost per setting, and what a 10 s run (the thesis' TimeMax) would take at that rate."""
    if not bench:
        return ""
    out = ["\n**Cost per step** (`tisph bench`, variation 1, CPU; each entry one bench, settings "
           "interleaved in one session)\n",
           "| dp (m) | particles | model | precision | ms/step (each bench) | M particle-steps/s | forces share | "
           "bytes/particle | peak RSS (MiB) | ms/step against no model, f64 | steps for 10 s | 10 s run (min) |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    base = {}
    for key in sorted(bench, key=lambda k: (-k[0], k[3] != "f64", k[2] != "none", k[2])):
        dp, visc, turb, prec = key
        rs = bench[key]
        ms = float(np.median([r["step_ms"] for r in rs]))
        if turb == "none" and prec == "f64":
            base[dp] = ms
        model = f"{MODEL_WORDS[turb]} ({visc})"
        rel = f"{ms / base[dp]:.2f}" if dp in base else "-"
        each = ", ".join(f"{r['step_ms']:.2f}" for r in rs)
        steps = 10.0 / float(np.median([r["dt_mean"] for r in rs]))  # dt at the start, at rest
        out.append(f"| {dp:g} | {rs[0]['particles']:,} | {model} | {prec} | "
                   f"{each} | "
                   f"{np.median([r['particle_steps_per_s'] for r in rs]) / 1e6:.2f} | "
                   f"{np.median([r['phase_share']['forces'] for r in rs]):.0%} | {rs[0]['bytes_per_particle']:.0f} | "
                   f"{max(r['peak_rss_bytes'] for r in rs) / 2**20:.0f} | {rel} | {steps:,.0f} | "
                   f"{steps * ms / 1000 / 60:.0f} |")
    return "\n".join(out) + "\n"


START_TRANSIENT = 0.3  # s: the start's acoustic transient (the columns settle from a lattice)


def scene_table(runs: list[Run], dp: float, after: float = 2.0, width: float = 0.05) -> str:
    """What the text of docs/validation.md quotes from each scene's no-model and SPS runs at dp:
    the largest crest at the probe, eta's RMS and p_wall's swing (the standard deviation of its
    running mean) once the response has built up (t > after), and p_wall's acoustic noise (the
    standard deviation of the raw rows about that running mean)."""
    out = [f"\n**The four tanks at dp = {dp:g} m** (t > {after:g} s for RMS and swing; p_wall~: "
           f"{width * 1000:.0f} ms running mean)\n",
           "| scene | model | largest crest (mm, at s) | eta RMS (mm) | p_wall~ std (Pa) | p_wall noise std (Pa) | "
           "simulated (s) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for scene in SCENES:
        for turb in ("none", "sps", "mixing_length"):
            r = pick(runs, scene, dp, turb)
            if r is None:
                continue
            t, eta = r.series("eta")
            tp, p = r.series("p_wall")
            late, late_p = t > after, tp > after
            mean = smooth(tp, p, width)
            crest = int(np.argmax(eta))
            out.append(f"| {TITLE[scene]} | {MODEL_WORDS[turb]} | {eta[crest] * 1000:.0f} ({t[crest]:.2f}) | "
                       f"{np.sqrt(np.mean(eta[late] ** 2)) * 1000:.0f} | {np.std(mean[late_p]):.0f} | "
                       f"{np.std((p - mean)[late_p]):.0f} | {r.summary['t_end']:.2f} |")
    out += ["", f"| variation | first t > {START_TRANSIENT:g} s where p_wall~ with and without the baffle differ by "
            "> 100 Pa (s) | "
            "p_wall~ std, baffle / no baffle |", "| --- | --- | --- |"]
    for var in ("v1", "v2"):
        plain, baffle = pick(runs, f"sloshing_{var}", dp), pick(runs, f"sloshing_{var}_baffle", dp)
        if plain is None or baffle is None:
            continue
        (t0, p0), (t1, p1) = plain.series("p_wall"), baffle.series("p_wall")
        m0, m1 = smooth(t0, p0, width), np.interp(t0, t1, smooth(t1, p1, width))
        apart = np.nonzero((np.abs(m0 - m1) > 100.0) & (t0 > START_TRANSIENT))[0]
        late = t0 > after
        out.append(f"| {var[1]} | {t0[apart[0]]:.2f} | {np.std(m1[late]) / np.std(m0[late]):.2f} |" if len(apart)
                   else f"| {var[1]} | never | {np.std(m1[late]) / np.std(m0[late]):.2f} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories (searched for summary.json)")
    p.add_argument("--out", type=Path, default=Path("docs/figures"), help="where the PNGs go")
    p.add_argument("--dp", type=float, nargs=2, default=[0.025, 0.02], metavar=("COARSE", "FINE"),
                   help="the two resolutions (default 0.025 0.02)")
    p.add_argument("--tables", type=Path, help="write the markdown tables here (also printed)")
    p.add_argument("--roundoff", type=Path, nargs="*", default=[],
                   help="directories of twin runs (same settings, other summation order) for the round-off floor")
    p.add_argument("--bench", type=Path, nargs="*", default=[],
                   help="directories of `tisph bench --json` files (variation 1): the cost of each setting")
    p.add_argument("--early", default="0,3", help="the early window T0,T1 of the model tables (default 0,3)")
    p.add_argument("--pressure-dp", type=float, help="the resolution of p_wall.png (default: COARSE)")
    p.add_argument("--model-dp", type=float, help="the resolution the model tables compare at (default: COARSE)")
    a = p.parse_args(argv)
    runs = find_runs(a.dirs)
    bench = read_bench(a.bench)
    if not runs:
        print(f"no finished runs under {', '.join(map(str, a.dirs))}", file=sys.stderr)
        return 1
    print(f"{len(runs)} runs", file=sys.stderr)
    dps = sorted(a.dp, reverse=True)
    a.out.mkdir(parents=True, exist_ok=True)
    made = [eta_figure(runs, "v1", dps, a.out / "eta_v1.png"),
            eta_figure(runs, "v2", dps, a.out / "eta_v2.png"),
            eta_linear_figure(runs, dps, a.out / "eta_linear_v1.png"),
            pressure_figure(runs, a.pressure_dp or dps[0], a.out / "p_wall.png"),
            precision_figure(runs, "sloshing_v1", dps[0], a.out / "f32_f64.png"),
            speed_accuracy(runs, bench, a.out / "speed_accuracy_v1.png") if bench else None]
    for m in made:
        if m:
            print(f"wrote {m}", file=sys.stderr)
    text = (tables(runs, dps, find_runs(a.roundoff), scoring.parse_window(a.early), a.model_dp)
            + scene_table(runs, dps[-1])
            + bench_table(bench))
    if a.tables:
        a.tables.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
