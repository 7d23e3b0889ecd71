"""Where a run may go: the architectures and precisions, and the check of both.

Apart from tisph.backend because that module imports Taichi: the commands check
their options here first, and nothing loads Taichi until a command needs it
(`cuda_available` imports it only where a CUDA driver is present).
"""
from __future__ import annotations

from .config import ConfigError

ARCHS = ("cpu", "cuda")
PRECISIONS = ("f64", "f32")


def cuda_available() -> bool:
    """True where a CUDA driver is present and Taichi can use it."""
    import ctypes.util

    if ctypes.util.find_library("cuda") is None:  # no driver: do not let Taichi probe (it logs)
        return False
    try:
        import taichi as ti
        from taichi.lang.misc import is_arch_supported
        return bool(is_arch_supported(ti.cuda))
    except Exception:  # older or stripped builds
        return False


def check(arch: str, precision: str, device: bool = True) -> None:
    """ConfigError for an arch or precision that is not offered, or (`device`) for CUDA where it is missing."""
    if arch not in ARCHS:
        raise ConfigError(f"--arch {arch!r}: must be one of {', '.join(ARCHS)}")
    if precision not in PRECISIONS:
        raise ConfigError(f"--precision {precision!r}: must be one of {', '.join(PRECISIONS)}")
    if device and arch == "cuda" and not cuda_available():
        raise ConfigError("--arch cuda: CUDA is not available on this machine; --arch cpu works")
