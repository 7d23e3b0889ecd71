"""Which renderer works on this machine: GGUI (Vulkan) or the ti.GUI fallback.

A missing or broken Vulkan can abort the whole process inside Taichi, so the GGUI
path is probed once in a child process (Taichi on the same arch, one hidden
window, one frame read back and checked) and the answer is kept for the life of
this process.  `TISPH_RENDERER=ggui|fallback` forces a choice (tests use it; `ggui`
where Vulkan does not work is an error rather than a silent fallback).
"""
from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
import tempfile

from ..config import ConfigError

ENV = "TISPH_RENDERER"
CHOICES = ("auto", "ggui", "fallback")
PROBE_TIMEOUT_S = 120
PROBE = """
import sys
import taichi as ti
ti.init(arch=getattr(ti, sys.argv[1]), log_level=ti.ERROR)
window = ti.ui.Window("tisph probe", (32, 16), show_window=False, vsync=False)
canvas = window.get_canvas()
canvas.set_background_color((1.0, 0.0, 0.0))
image = window.get_image_buffer_as_numpy()
assert image.shape[:2] == (32, 16) and image[:, :, 0].min() > 0.9 and image[:, :, 1].max() < 0.1, "blank frame"
print("tisph-probe ok")
"""
_status: dict[str, tuple[bool, str]] = {}
_noticed = False


def vulkan_status(arch: str = "cpu") -> tuple[bool, str]:
    """(True, what draws it) if a GGUI window renders here on `arch`, else (False, why not)."""
    if arch in _status:
        return _status[arch]
    if ctypes.util.find_library("vulkan") is None:
        result = (False, "no Vulkan loader (libvulkan.so.1)")
    else:
        try:
            with tempfile.TemporaryDirectory() as scratch:  # ImGui may leave an imgui.ini where it runs
                child = subprocess.run([sys.executable, "-c", PROBE, arch], capture_output=True, text=True,
                                       timeout=PROBE_TIMEOUT_S, cwd=scratch)
            said = child.stdout + child.stderr
            if child.returncode == 0 and "tisph-probe ok" in child.stdout:
                result = (True, "an offscreen GGUI window renders")
            else:
                lines = [ln.strip() for ln in said.splitlines() if ln.strip() and not ln.startswith("[Taichi]")]
                why = lines[-1] if lines else f"exit status {child.returncode}"
                result = (False, f"a GGUI window fails: {why[:160]}")
        except subprocess.TimeoutExpired:
            result = (False, f"a GGUI window did not open within {PROBE_TIMEOUT_S} s")
    _status[arch] = result
    return result


def renderer_choice(choice: str | None = None) -> str:
    choice = choice or os.environ.get(ENV) or "auto"
    if choice not in CHOICES:
        raise ConfigError(f"{ENV}={choice!r}: must be one of {', '.join(CHOICES)}")
    return choice


def choose(arch: str = "cpu", choice: str | None = None, stream=sys.stderr):
    """A renderer object (`.draw(...)`, `.name`): GGUI where Vulkan works, else ti.GUI with a one-line notice."""
    global _noticed
    choice = renderer_choice(choice)
    if choice == "fallback":
        from .fallback import FallbackRenderer

        return FallbackRenderer()
    works, detail = vulkan_status(arch)
    if works:
        from .ggui import GGUIRenderer

        return GGUIRenderer()
    if choice == "ggui":
        raise ConfigError(f"{ENV}=ggui: GGUI does not work here ({detail})")
    if not _noticed:
        print(f"tisph: Vulkan is not usable here ({detail}); rendering with ti.GUI instead, same layout",
              file=stream)
        _noticed = True
    from .fallback import FallbackRenderer

    return FallbackRenderer()
