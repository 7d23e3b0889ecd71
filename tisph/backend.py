"""Taichi start-up: one architecture and one floating-point precision per process.

Precision: f64 is the default.  Positions are absolute (metres in a ~2 m box), and
a symplectic step moves a particle by ~1e-5 m at dp = 0.008 m; in f32 (7 digits)
each update is rounded by ~1e-7 m, 1% of the step, and over the 1e5-1e6 steps
of a 10 s run that round-off drifts positions visibly (the thesis ran
DualSPHysics with PosDouble=1 for the same reason).  f32 is offered for speed.
"""
from __future__ import annotations

import taichi as ti

from . import archs, fast_compile

_current: tuple[str, str] | None = None


def init(arch: str = "cpu", precision: str = "f64", **taichi_options) -> None:
    """Initialise Taichi once; a change of arch or precision resets it (old fields die).

    `taichi_options` go to `ti.init` on a first start (the profile benchmark's kernel profiler)."""
    global _current
    if _current == (arch, precision):
        return
    archs.check(arch, precision)  # ConfigError for a value not offered
    arch, precision = archs.resolve(arch, precision)  # gpu: cuda or vulkan; ConfigError where it is missing
    if _current == (arch, precision):
        return
    if _current is not None:
        ti.reset()
    fast_compile.install()
    ti.init(arch=getattr(ti, arch), default_fp=getattr(ti, precision), default_ip=ti.i32,
            log_level=ti.WARN, random_seed=0, **taichi_options)
    _current = (arch, precision)


def real():
    """The floating-point type of the current precision."""
    if _current is None:
        raise RuntimeError("tisph.backend.init() must be called first")
    return getattr(ti, _current[1])


def current() -> tuple[str, str]:
    if _current is None:
        raise RuntimeError("tisph.backend.init() must be called first")
    return _current
