"""Where a run may go: the architectures and precisions, and the check of both.

Apart from tisph.backend because that module imports Taichi: the commands check
their options here first, and nothing loads Taichi until a command needs it
(`cuda_available` imports it only where a CUDA driver is present; the Vulkan device is
probed in a child process, so a broken driver cannot take the command down).

- cpu: Taichi's LLVM CPU backend, the symmetric pair pass and the neighbour list;
- cuda: NVIDIA GPUs; vulkan: any Vulkan 1.x device (AMD, Intel, Apple through MoltenVK,
  NVIDIA, or Mesa's software lavapipe, which runs the same SPIR-V on the CPU): both run the
  GPU code path (the gather pass with atomics and the atomic neighbour sort);
- gpu: CUDA where it works, else Vulkan.
"""
from __future__ import annotations

import functools
import os
import re
import subprocess
import sys
import tempfile

from .config import ConfigError

ARCHS = ("cpu", "cuda", "vulkan", "gpu")
PRECISIONS = ("f64", "f32")

VULKAN_PROBE = """
import sys
import taichi as ti
ti.init(arch=ti.vulkan, log_level=ti.TRACE)  # the trace names the device it picks
x = ti.field(ti.f32, 64)
@ti.kernel
def fill():
    for i in x:
        ti.atomic_add(x[i % 8], 1.0)
fill()
assert float(x.to_numpy().sum()) == 64.0
print("tisph-vulkan ok")
y = ti.field(ti.f64, 8)
@ti.kernel
def fill64():
    for i in y:
        y[i] = ti.sqrt(ti.cast(2.0, ti.f64)) * i
fill64()
assert abs(float(y.to_numpy()[1]) - 2.0 ** 0.5) < 1e-15
print("tisph-vulkan f64")
"""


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


@functools.lru_cache(maxsize=1)
def vulkan_device() -> dict:
    """What Taichi's Vulkan backend finds here, from a child process: {"works", "f64", "device",
    "software", "detail"} (software: Mesa's lavapipe, which runs on the CPU)."""
    import ctypes.util

    if ctypes.util.find_library("vulkan") is None:
        return {"works": False, "f64": False, "device": "", "software": False,
                "detail": "no Vulkan loader (libvulkan.so.1)"}
    try:
        with tempfile.TemporaryDirectory() as scratch:
            probe = os.path.join(scratch, "probe.py")  # Taichi reads a kernel's source: a file, not -c
            with open(probe, "w") as f:
                f.write(VULKAN_PROBE)
            child = subprocess.run([sys.executable, probe], capture_output=True, text=True, timeout=300, cwd=scratch)
    except subprocess.TimeoutExpired:
        return {"works": False, "f64": False, "device": "", "software": False,
                "detail": "a test kernel did not finish within 300 s"}
    out = child.stdout + child.stderr
    found = re.search(r'Vulkan Device "([^"]+)" supports', out)
    device = found.group(1) if found else "unnamed"
    works = "tisph-vulkan ok" in out
    lines = [ln for ln in out.splitlines() if ln.strip() and not ln.startswith(("[Taichi]", "tisph-", "[T ", "[D ", "[I "))]
    return {"works": works, "f64": "tisph-vulkan f64" in out, "device": device,
            "software": "llvmpipe" in device.lower() or "lavapipe" in device.lower(),
            "detail": "" if works else (lines[-1][:160] if lines else f"exit status {child.returncode}")}


def check_models(arch: str, precision: str, values: dict) -> None:
    """ConfigError for a model Vulkan cannot compile in f64: SPIR-V's GLSL.std.450 has pow
    (and exp, log) for 32-bit floats only, and Fourtakas' diffusion and Tait with gamma != 7
    raise to a real power."""
    if arch != "vulkan" or precision != "f64":
        return
    if values["physics.density_diffusion"] == "fourtakas":
        raise ConfigError("physics.density_diffusion = 'fourtakas': needs pow in f64, which Vulkan lacks; "
                          "use 'molteni' or --precision f32 on --arch vulkan")
    if values["physics.eos"] == "tait" and values["physics.gamma"] != 7.0:
        raise ConfigError(f"physics.gamma = {values['physics.gamma']:g}: Tait with gamma != 7 needs pow in f64, "
                          "which Vulkan lacks; use gamma = 7, the linear EOS or --precision f32 on --arch vulkan")


def check(arch: str, precision: str) -> None:
    """ConfigError for an arch or precision that is not offered (whether this machine has the
    device is `resolve`'s question, asked where a command is about to start Taichi)."""
    if arch not in ARCHS:
        raise ConfigError(f"--arch {arch!r}: must be one of {', '.join(ARCHS)}")
    if precision not in PRECISIONS:
        raise ConfigError(f"--precision {precision!r}: must be one of {', '.join(PRECISIONS)}")


def resolve(arch: str, precision: str, notice=None) -> tuple[str, str]:
    """The arch and precision a run gets: `gpu` becomes cuda or vulkan; f64 on a Vulkan device
    without it is an error, or f32 with a notice (to `notice`, a stream) where the arch asked
    was `gpu`.  ConfigError where the device is missing."""
    if arch == "cpu":
        return arch, precision
    if arch in ("cuda", "gpu") and cuda_available():
        return "cuda", precision
    if arch == "cuda":
        raise ConfigError("--arch cuda: CUDA is not available on this machine; --arch cpu works")
    vk = vulkan_device()
    if not vk["works"]:
        what = "neither CUDA nor Vulkan is" if arch == "gpu" else "Vulkan is not"
        raise ConfigError(f"--arch {arch}: {what} available on this machine ({vk['detail']}); --arch cpu works "
                          "(Debian/Ubuntu: apt-get install mesa-vulkan-drivers gives software Vulkan)")
    if precision == "f64" and not vk["f64"]:
        if arch != "gpu":
            raise ConfigError(f"--arch vulkan: the device ({vk['device']}) has no f64; --precision f32 runs on it")
        precision = "f32"
        if notice is not None:
            print(f"tisph: the Vulkan device ({vk['device']}) has no f64: running in f32", file=notice)
    return "vulkan", precision
