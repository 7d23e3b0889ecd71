"""Charts with matplotlib (a plain dependency of tisph): speed against accuracy, probe series.

Figures are drawn on matplotlib's Agg canvas directly (no pyplot, no global
backend), so they work on servers and inside worker processes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .scoring import pareto_front


@dataclass(frozen=True)
class Point:
    label: str  # written beside the marker (e.g. "dp=0.02")
    wall_s: float
    error: float
    status: str  # "ok", "unstable", ...
    reference: bool = False  # the run the others are scored against
    group: str = ""  # runs of one group (e.g. "turbulence=sps") share a colour and marker, joined by a line


MARKERS = ("o", "s", "^", "D", "v", "P", "<", ">")


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def speed_accuracy_chart(path: Path, points: list[Point], ylabel: str, title: str = "") -> Path:
    """Error against wall time, one marker per run; the Pareto front of the stable runs drawn.

    Runs of one group share a colour and marker and are joined by a thin line in
    order of wall time. Unstable runs are red crosses, placed at the error of the part
    they ran (or along the top edge where nothing could be scored); the reference run,
    whose error is zero by definition, is a dotted vertical line at its wall time.
    """
    fig = _figure(7.5, 5.0)
    ax = fig.add_subplot()
    ok = [p for p in points if p.status == "ok" and not p.reference and math.isfinite(p.error)]
    bad = [p for p in points if p.status != "ok"]
    scored = [p.error for p in ok + bad if math.isfinite(p.error)]
    log_y = bool(scored) and min(scored) > 0 and max(scored) / min(scored) > 20
    walls = [p.wall_s for p in points if p.wall_s > 0]
    log_x = bool(walls) and max(walls) / min(walls) > 20
    top = (max(scored) * (2.0 if log_y else 1.15)) if scored else 1.0
    groups = list(dict.fromkeys(p.group for p in points))
    for gi, g in enumerate(groups):
        mine = sorted((p for p in ok if p.group == g), key=lambda p: p.wall_s)
        if not mine:
            continue
        color = f"C{gi % 10}"
        ax.plot([p.wall_s for p in mine], [p.error for p in mine], ls="-", lw=0.8, alpha=0.5, color=color)
        ax.scatter([p.wall_s for p in mine], [p.error for p in mine], marker=MARKERS[gi % len(MARKERS)], s=46,
                   color=color, zorder=3, label=g or "stable run")
    front = [ok[i] for i in pareto_front([p.wall_s for p in ok], [p.error for p in ok])]
    if len(front) > 1:
        ax.step([p.wall_s for p in front], [p.error for p in front], where="post", color="black",
                alpha=0.45, lw=2.5, zorder=2, label="Pareto front")
    elif front:
        ax.scatter([front[0].wall_s], [front[0].error], marker="o", s=160, facecolors="none",
                   edgecolors="black", zorder=2, label="Pareto front")
    if bad:
        ax.scatter([p.wall_s for p in bad], [p.error if math.isfinite(p.error) else top for p in bad],
                   marker="X", s=80, color="tab:red", zorder=4, label="unstable (error of the part it ran)")
    for p in points:
        if p.reference:
            ax.axvline(p.wall_s, color="0.4", ls=":", lw=1.2)
            ax.annotate(f"reference: {p.label} {p.group}".strip(), (p.wall_s, 1.0),
                        xycoords=("data", "axes fraction"), xytext=(3, -12), textcoords="offset points",
                        fontsize=8, color="0.3")
    for p in ok + bad:
        gi = groups.index(p.group)
        y = p.error if math.isfinite(p.error) else top
        ax.annotate(p.label, (p.wall_s, y), xytext=(6, 4 - 11 * (gi % 3)), textcoords="offset points",
                    fontsize=8, color="tab:red" if p.status != "ok" else f"C{gi % 10}")
    if log_x:
        ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    elif scored:
        ax.set_ylim(0.0, top * 1.1)
    ax.set_xlabel("wall time of the stepping (s, compilation excluded)")
    ax.set_ylabel(ylabel, fontsize=9)
    ax.set_title(title or "speed against accuracy", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if ok or bad:
        ax.legend(fontsize=8, loc="best")
    fig.savefig(path)
    return Path(path)


def probe_chart(path: Path, series: list[tuple], reference: tuple | None, column: str, unit: str,
                title: str = "", window: tuple[float, float] | None = None) -> Path:
    """Probe series (label, t, y, status) against the reference (label, t, y), the window shaded."""
    fig = _figure(8.0, 4.2)
    ax = fig.add_subplot()
    if reference is not None:
        label, t, y = reference
        ax.plot(t, y, color="black", lw=2.0, alpha=0.8, label=label, zorder=3)
    for label, t, y, status in series:
        ax.plot(t, y, lw=1.0, ls="-" if status == "ok" else "--", label=label if status == "ok"
                else f"{label} ({status})")
    if window is not None:
        ax.axvspan(*window, color="0.85", alpha=0.4, lw=0, label="scored window")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{column} ({unit})" if unit else column)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best", ncol=2)
    fig.savefig(path)
    return Path(path)
