"""`tisph doctor`: which archs (cpu, cuda, vulkan: which device, software or GPU, f64 or not) and
which renderer work on this machine, and the picture packages.

Each arch is tried in a child process (Taichi initialises once per process, and
a broken driver must not take this one down): a small kernel is compiled and run
and its result checked.  The renderer line says what `tisph run --render` and
`tisph compare` will draw with.
"""
from __future__ import annotations

import glob
import importlib.metadata
import os
import platform
import subprocess
import sys
import tempfile

from .detect import ENV, vulkan_status

ARCH_PROBE = """
import sys
import taichi as ti
ti.init(arch=getattr(ti, sys.argv[1]), log_level=ti.ERROR)
x = ti.field(ti.f32, 64)
@ti.kernel
def fill():
    for i in x:
        x[i] = 2.0 * i
fill()
assert abs(float(x.to_numpy().sum()) - 4032.0) < 1e-3
print("tisph-probe ok", ti.lang.impl.current_cfg().arch.name)
"""
ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")


def arch_status(arch: str) -> tuple[bool, str]:
    """(works, detail) for a Taichi arch, from a child process."""
    if arch == "cuda":
        from ..archs import cuda_available

        if not cuda_available():
            return False, "no CUDA driver or device (libcuda not found, or Taichi cannot use it)"
    if arch == "vulkan":
        from ..archs import vulkan_device

        vk = vulkan_device()
        if not vk["works"]:
            return False, vk["detail"]
        kind = "software (Mesa's lavapipe, on the CPU: not a GPU figure)" if vk["software"] else "a GPU"
        return True, f"device {vk['device']}: {kind}; f64 {'yes' if vk['f64'] else 'no (runs take --precision f32)'}"
    try:
        with tempfile.TemporaryDirectory() as scratch:
            probe = os.path.join(scratch, "probe.py")  # Taichi reads a kernel's source: a file, not -c
            with open(probe, "w") as f:
                f.write(ARCH_PROBE)
            child = subprocess.run([sys.executable, probe, arch], capture_output=True, text=True,
                                   timeout=300, cwd=scratch)
    except subprocess.TimeoutExpired:
        return False, "a test kernel did not finish within 300 s"
    if child.returncode == 0 and "tisph-probe ok" in child.stdout:
        return True, f"a test kernel ran ({child.stdout.split('tisph-probe ok', 1)[1].strip()})"
    lines = [ln for ln in (child.stdout + child.stderr).splitlines() if ln.strip() and not ln.startswith("[Taichi]")]
    return False, lines[-1][:160] if lines else f"exit status {child.returncode}"


def vulkan_drivers() -> list[str]:
    """Installed Vulkan ICDs by file name (lvp = Mesa's software lavapipe)."""
    names = sorted({os.path.basename(p).split("_icd")[0] for d in ICD_DIRS for p in glob.glob(f"{d}/*.json")})
    return names


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "missing"


def report() -> str:
    lines = [f"python {platform.python_version()}, taichi {_version('taichi')}, numpy {_version('numpy')}, "
             f"h5py {_version('h5py')}, pillow {_version('pillow')}, imageio {_version('imageio')}, "
             f"imageio-ffmpeg {_version('imageio-ffmpeg')}"]
    working = []
    for arch in ("cpu", "cuda", "vulkan"):
        ok, detail = arch_status(arch)
        lines.append(f"arch {arch}: {'works' if ok else 'not available'}: {detail}")
        if ok:
            working.append(arch)
    drivers = vulkan_drivers()
    for arch in (a for a in working if a != "vulkan"):  # the renderer draws with GGUI on Vulkan either way
        ok, detail = vulkan_status(arch)
        icds = (f"; Vulkan drivers: {', '.join(drivers)}" + (" (lvp: Mesa's software lavapipe)" if "lvp" in drivers
                                                            else "")) if drivers else "; no Vulkan driver installed"
        if ok:
            lines.append(f"renderer on {arch}: ggui ({detail}{icds})")
        else:
            lines.append(f"renderer on {arch}: fallback ti.GUI ({detail}{icds}; Debian/Ubuntu: "
                         "apt-get install mesa-vulkan-drivers for software Vulkan)")
    forced = os.environ.get(ENV)
    if forced:
        lines.append(f"{ENV}={forced} is set: it overrides the choice above")
    try:
        import imageio_ffmpeg

        lines.append(f"video: ffmpeg {imageio_ffmpeg.get_ffmpeg_version()} ({imageio_ffmpeg.get_ffmpeg_exe()})")
    except (ImportError, RuntimeError) as e:
        lines.append(f"video: not available ({e}); pip install imageio-ffmpeg")
    return "\n".join(lines)
