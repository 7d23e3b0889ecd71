"""A sweep's results: scored against the reference, tabulated in sweep.csv, charted.

`choose_scoring` checks the reference options against the scene before anything
runs; `score_cases` scores each finished case's probe series (`tisph.analysis.scoring`);
`rows` / `write_csv` make the table; `charts` draws speed_accuracy.png and
probes.png (`tisph.analysis.plots`, where matplotlib is installed); `report` does all of it
for a swept plan.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .analysis import scoring
from .config import ConfigError, Settings
from .files import write_atomic
from .sweep_plan import Case, fmt, say, short

REFERENCE_WORDS = ("auto", "linear", "finest")


# -- scoring --------------------------------------------------------------------------
@dataclass
class Scoring:
    column: str
    unit: str
    kind: str  # "linear", "finest", "file" or "none"
    reference_file: scoring.Reference | None = None
    window: tuple[float, float] | None = None
    reference_case: Case | None = None

    def describe(self) -> str:
        if self.kind == "linear":
            return "linear solution"
        if self.kind == "finest":
            return f"finest run ({self.reference_case.label})" if self.reference_case else "finest run"
        if self.kind == "file":
            return self.reference_file.label
        return "none"


def choose_scoring(settings: Settings, reference: str, column: str | None, window: str | None,
                   varies: list[tuple[str, list]]) -> Scoring:
    """Check the reference options against the scene before anything runs."""
    probes = {p.name: p for p in settings.probes}
    if column is None:
        column = next((p.name for p in settings.probes if p.type == "elevation"),
                      settings.probes[0].name if settings.probes else None)
    elif column not in probes:
        names = ", ".join(probes) or "none"
        raise ConfigError(f"--column {column!r}: not a probe of {settings.source}; its probes: {names}")
    unit = "" if column is None else ("m" if probes[column].type == "elevation" else "Pa")
    win = scoring.parse_window(window) if window else None
    varied = {k for k, _ in varies}
    dp_values = dict(varies).get("resolution.dp", [])
    if column is None:
        if reference not in ("auto",):
            raise ConfigError(f"--reference {reference}: the scene {settings.source} has no probes to score")
        return Scoring(column, unit, "none", window=win)
    why_not_linear = scoring.linear_unsupported(settings)
    if reference == "auto":
        if not why_not_linear and not varied & {"motion.type", "baffle.enabled"}:
            reference = "linear"
        elif len(dp_values) > 1:
            reference = "finest"
        else:
            return Scoring(column, unit, "none", window=win)
    if reference == "linear":
        if why_not_linear:
            raise ConfigError(f"--reference linear: does not apply to {settings.source}: {why_not_linear}; "
                              f"use --reference finest or FILE.csv")
        probe = probes[column]
        if probe.type == "pressure" and probe.z > settings["fluid.depth"]:
            raise ConfigError(f"--column {column!r}: the pressure probe is above the still level; "
                              f"the linear reference holds below it only")
        return Scoring(column, unit, "linear", window=win)
    if reference == "finest":
        if len(dp_values) < 2:
            raise ConfigError("--reference finest: needs --vary resolution.dp with two or more values")
        return Scoring(column, unit, "finest", window=win)
    path = Path(reference)
    if not path.is_file():
        raise ConfigError(f"--reference {reference}: no such file; use one of {', '.join(REFERENCE_WORDS)} "
                          f"or a CSV file with columns t,{column}")
    return Scoring(column, unit, "file", scoring.csv_reference(path, column), window=win)


def _series(case: Case, column: str):
    path = case.dir / "probes.csv"
    if not path.exists():
        return None
    cols = scoring.read_columns(path)
    if "t" not in cols or column not in cols:
        return None
    return cols["t"], cols[column]


def score_cases(cases: list[Case], sc: Scoring) -> None:
    """Fill each case's `score` (and pick the finest run as the reference where asked)."""
    done = [c for c in cases if c.result.get("summary")]
    if sc.kind == "finest":
        ok = [c for c in done if c.result["summary"]["status"] == "ok"]
        sc.reference_case = min(ok, key=lambda c: (c.settings.dp, c.index)) if ok else None
    for c in cases:
        c.result["score"] = scoring.Score.empty()
        c.result["series"] = _series(c, sc.column) if sc.column else None
    for c in done:
        series = c.result["series"]
        if series is None or sc.kind == "none":
            continue
        summary = c.result["summary"]
        window = sc.window
        if sc.kind == "linear":
            probe = next(p for p in c.settings.probes if p.name == sc.column)
            ref = scoring.linear_reference(c.settings, probe, c.settings["time.t_end"],
                                           summary.get("tank_length"), summary.get("still_level"))
        elif sc.kind == "finest":
            if sc.reference_case is None or sc.reference_case.result["series"] is None:
                continue
            t, y = sc.reference_case.result["series"]
            t, y = scoring.finite(t, y)
            ref = scoring.Reference(sc.describe(), t, y)
        else:
            ref = sc.reference_file
        c.result["reference"] = ref
        c.result["score"] = scoring.score(*series, ref, window)


def report(out_dir: Path, cases: list[Case], sc: Scoring, metric: str, varied_keys: list[str], title: str) -> None:
    """Score the cases, write DIR/sweep.csv and the charts, print the table."""
    score_cases(cases, sc)
    table = rows(cases, sc, metric)
    write_csv(out_dir / "sweep.csv", table, varied_keys)
    written = charts(out_dir, cases, sc, metric, title)
    say(f"sweep: wrote {out_dir / 'sweep.csv'}" + "".join(f", {p}" for p in written))
    print_table(table, varied_keys)


# -- the table and the charts ---------------------------------------------------------------
SUMMARY_COLUMNS = ("status", "reason", "particles", "steps", "t_end", "wall_s", "compile_s",
                   "particle_steps_per_s", "bytes_per_particle")
SCORE_COLUMNS = ("rms", "rms_rel", "peak", "ks", "corr", "score_t_min", "score_t_max")


def rows(cases: list[Case], sc: Scoring, metric: str) -> list[dict]:
    """One row per case for sweep.csv; `pareto` marks the stable runs no other beats on time and error."""
    scored = [_ok(c) and c is not sc.reference_case for c in cases]
    front = set(scoring.pareto_front(
        [c.result["summary"]["wall_s"] if ok else math.nan for c, ok in zip(cases, scored)],
        [getattr(c.result["score"], metric) if ok else math.nan for c, ok in zip(cases, scored)]))
    out = []
    for i, c in enumerate(cases):
        s = c.result.get("summary") or {}
        row = {"case": c.id, **{k: v for k, v in c.varied.items()}}
        status = s.get("status") or c.result.get("status", "not run")
        row.update({"status": status, "reason": s.get("reason") or c.result.get("stderr", "")})
        row["particles"] = s.get("particles_fluid", 0) + s.get("particles_boundary", 0) if s else ""
        for k in SUMMARY_COLUMNS[3:]:
            row[k] = s.get(k, "")
        row.update({k: ("" if (isinstance(v, float) and math.isnan(v)) else v)
                    for k, v in c.result["score"].as_row().items()})
        row["reference"] = "self" if c is sc.reference_case else sc.describe()
        row["pareto"] = i in front
        row["ran_now"] = c.ran_now
        row["dir"] = str(c.dir)
        out.append(row)
    return out


def _ok(c: Case) -> bool:
    return bool(c.result.get("summary")) and c.result["summary"]["status"] == "ok"


def write_csv(path: Path, table: list[dict], varied_keys: list[str]) -> None:
    columns = ["case", *varied_keys, *SUMMARY_COLUMNS, *SCORE_COLUMNS, "reference", "pareto", "ran_now", "dir"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    w.writerows(table)
    write_atomic(path, buf.getvalue())


def charts(out_dir: Path, cases: list[Case], sc: Scoring, metric: str, title: str) -> list[Path]:
    """speed_accuracy.png and probes.png; none (with a notice) where matplotlib is missing."""
    try:
        from .analysis import plots
    except ImportError:
        say("sweep: matplotlib is not installed (pip install matplotlib): no charts written")
        return []
    written = []
    points = []
    for c in cases:
        s = c.result.get("summary")
        if not s:
            continue
        dp_varied = "resolution.dp" in c.varied
        tag = f"dp={c.settings.dp:g}" if dp_varied else c.label
        group = " ".join(f"{short(k)}={fmt(v)}" for k, v in c.varied.items() if k != "resolution.dp")
        points.append(plots.Point(tag, s["wall_s"], getattr(c.result["score"], metric), s["status"],
                                  c is sc.reference_case, group if dp_varied else ""))
    unit = "" if metric in ("ks", "rms_rel") else sc.unit
    ylabel = {"rms": "RMS error", "rms_rel": "RMS error / reference peak", "peak": "peak error",
              "ks": "Kolmogorov-Smirnov statistic"}[metric]
    ylabel = f"{ylabel} of {sc.column}" + (f" ({unit})" if unit else "") + f" vs {sc.describe()}"
    written.append(plots.speed_accuracy_chart(out_dir / "speed_accuracy.png", points, ylabel, title))
    series = [(c.label, *c.result["series"], (c.result.get("summary") or {}).get("status", "?"))
              for c in cases if c.result.get("series") is not None]
    if series:
        ref = None
        if sc.kind != "none":
            ref_case = next((c for c in cases if c.result.get("reference") is not None), None)
            if ref_case is not None:
                r = ref_case.result["reference"]
                lo, hi = ref_case.result["score"].t_min, ref_case.result["score"].t_max
                if r.t is not None:
                    ref = (r.label, r.t, r.y)
                elif math.isfinite(lo):
                    tt = np.linspace(0.0, hi, 400)
                    ref = (r.label, tt, r.values(tt))
        written.append(plots.probe_chart(out_dir / "probes.png", series, ref, sc.column, sc.unit, title,
                                         _window_of(cases)))
    return written


def _window_of(cases: list[Case]):
    scores = [c.result["score"] for c in cases if c.result.get("score") and c.result["score"].n]
    return (min(s.t_min for s in scores), max(s.t_max for s in scores)) if scores else None


def print_table(table: list[dict], keys: list[str]) -> None:
    head = ["case", *map(short, keys), "status", "wall_s", "M_ps/s", "rms", "peak", "ks"]
    print("  ".join(head))
    for r in table:
        def f(v, spec=".3g"):
            return format(v, spec) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
        mps = r["particle_steps_per_s"] / 1e6 if isinstance(r["particle_steps_per_s"], float) else ""
        print("  ".join([r["case"], *(fmt(r[k]) for k in keys), r["status"], f(r["wall_s"]), f(mps),
                         f(r["rms"]), f(r["peak"]), f(r["ks"])]))
