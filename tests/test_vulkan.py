"""The GPU code path (gather pass with atomics, atomic neighbour sort) on Vulkan, against the CPU.

Where no GPU is at hand, Mesa's software lavapipe runs the same SPIR-V on the CPU (.ci/run
installs it): so these run on every machine with a Vulkan driver, skip elsewhere, and under
CI (`CI=true`) fail without one.  Each runs Taichi in a child process: the test session's
Taichi is on the CPU, one arch a process.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tisph import archs
from tisph.analysis.scoring import ks_statistic, read_columns, rms_error
from tisph.config import ConfigError

HERE = Path(__file__).resolve().parent
SHAKEN = """
[scene]
name = "arch_check"
[tank]
length = 0.3
height = 0.3
lid = false
[fluid]
depth = 0.2
[motion]
type = "sinusoid"
amplitude = 0.005
period = 0.5
[resolution]
dp = 0.01
[physics]
alpha = 0.02
[time]
t_end = 0.1
[output]
interval = 0.005
checkpoint_interval = 0.0
[[probes]]
name = "eta"
type = "elevation"
x = 0.02
[[probes]]
name = "p_low"
type = "pressure"
x = 0.0
z = 0.05
"""


def vulkan_or_skip():
    from conftest import skip_or_fail

    vk = archs.vulkan_device()
    if not vk["works"]:
        skip_or_fail(f"no Vulkan device for --arch vulkan ({vk['detail']}); apt-get install mesa-vulkan-drivers")
    return vk


def tisph(*args, cwd):
    return subprocess.run([sys.executable, "-m", "tisph", *map(str, args)], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


def shaken(scheme: str) -> str:
    """The shaken tank's scene under `scheme` (time.scheme)."""
    return SHAKEN.replace("[time]\n", f'[time]\nscheme = "{scheme}"\n')


def cpu_and_vulkan_runs(tmp_path, scheme: str):
    """`tisph run` of the shaken tank under `scheme` on the CPU and on Vulkan: each run's
    summary.json (checked ok, of the arch and scheme asked) and probe columns, by arch."""
    (tmp_path / "shaken.toml").write_text(shaken(scheme))
    summaries, runs = {}, {}
    for arch in ("cpu", "vulkan"):
        done = tisph("run", "shaken.toml", "--out", arch, "--arch", arch, cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-2000:]
        summary = summaries[arch] = json.loads((tmp_path / arch / "summary.json").read_text())
        assert summary["status"] == "ok" and summary["arch"] == arch and summary["scheme"] == scheme
        runs[arch] = read_columns(tmp_path / arch / "probes.csv")
    return summaries, runs


def test_force_pass_on_vulkan_matches_the_plain_transcription():
    """test_forces' NumPy transcription, at its disordered shaken state made on Vulkan, for the
    variants Vulkan compiles in f64 (both kernels, both EOS, both viscosities, with and without
    diffusion)."""
    vulkan_or_skip()
    variants = ["thesis", "wall-viscosity", "no-diffusion", "linear-cubic-laminar"]
    child = subprocess.run([sys.executable, str(HERE / "vulkan_forces.py"), *variants], capture_output=True,
                           text=True, timeout=600, cwd=HERE)
    assert child.returncode == 0, child.stderr[-2000:]
    errors = json.loads(child.stdout.strip().splitlines()[-1])
    for name in variants:
        assert errors[name]["moving"] > 0.01
        assert errors[name]["acc"] < 1e-9 and errors[name]["drho"] < 1e-9, (name, errors[name])


def test_a_shaken_tank_on_vulkan_follows_the_cpu_run_to_round_off(tmp_path):
    """The thesis compares CPU and GPU runs by RMS and KS: here the same 0.1 s on both paths
    (1,086 steps), every probe row within round-off of the CPU's."""
    vk = vulkan_or_skip()
    summaries, runs = cpu_and_vulkan_runs(tmp_path, "wcsph")
    assert all(summaries[arch]["precision"] == "f64" for arch in summaries)
    cpu, gpu = runs["cpu"], runs["vulkan"]
    assert len(cpu["t"]) == len(gpu["t"]) == 21
    np.testing.assert_allclose(gpu["t"], cpu["t"], rtol=1e-12)
    for probe, scale in (("eta", 0.01), ("p_low", 1000.0)):  # m, Pa
        assert np.abs(cpu[probe]).max() > 1e-3 * scale  # the probes do see the sloshing
        assert rms_error(gpu[probe], cpu[probe]) < 1e-6 * scale, probe
        assert ks_statistic(gpu[probe], cpu[probe]) <= 1.0 / len(cpu["t"]), probe
    assert vk["device"]


def test_dfsph_on_vulkan_follows_the_cpu_run_to_round_off(tmp_path):
    """DFSPH's GPU path (every loop parallel, the solves' sums and largest error by atomics, one
    launch a conjugate-gradient iteration) against the CPU's one-launch solves: the same 0.1 s
    of the shaken tank, the same steps and iterations, every probe row within round-off."""
    vulkan_or_skip()
    summaries, runs = cpu_and_vulkan_runs(tmp_path, "dfsph")
    figures = {arch: (s["steps"], s["dfsph"]["divergence_iterations_mean"], s["dfsph"]["density_iterations_mean"])
               for arch, s in summaries.items()}
    assert figures["vulkan"] == figures["cpu"] and figures["cpu"][1] >= 1.0
    cpu, gpu = runs["cpu"], runs["vulkan"]
    assert len(cpu["t"]) == len(gpu["t"]) == 21
    np.testing.assert_allclose(gpu["t"], cpu["t"], rtol=1e-12)
    for probe, scale in (("eta", 0.01), ("p_low", 1000.0)):  # m, Pa
        assert np.abs(cpu[probe]).max() > 1e-3 * scale
        assert rms_error(gpu[probe], cpu[probe]) < 1e-6 * scale, probe


def test_f64_models_vulkan_cannot_compile_are_refused_in_one_line(tmp_path):
    vulkan_or_skip()
    (tmp_path / "shaken.toml").write_text(SHAKEN)
    done = tisph("run", "shaken.toml", "--out", "out", "--arch", "vulkan", "--set",
                 "physics.density_diffusion=fourtakas", cwd=tmp_path)
    lines = [ln for ln in done.stderr.splitlines() if ln.strip() and not ln.startswith("[")]  # not Taichi's log
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "fourtakas" in lines[0] and "--precision f32" in lines[0]
    assert not (tmp_path / "out" / "probes.csv").exists()


def test_gpu_picks_cuda_then_vulkan_then_says_there_is_neither(monkeypatch):
    none = {"works": False, "f64": False, "device": "", "software": False, "detail": "no Vulkan loader"}
    lavapipe = {"works": True, "f64": True, "device": "llvmpipe", "software": True, "detail": ""}
    no_f64 = dict(lavapipe, f64=False, device="a phone GPU")
    monkeypatch.setattr(archs, "cuda_available", lambda: True)
    assert archs.resolve("gpu", "f64") == ("cuda", "f64")
    monkeypatch.setattr(archs, "cuda_available", lambda: False)
    for device, asked, got in ((lavapipe, ("gpu", "f64"), ("vulkan", "f64")),
                               (no_f64, ("gpu", "f64"), ("vulkan", "f32")),
                               (no_f64, ("vulkan", "f32"), ("vulkan", "f32"))):
        monkeypatch.setattr(archs, "vulkan_device", lambda d=device: d)
        assert archs.resolve(*asked) == got
    with pytest.raises(ConfigError, match="has no f64; --precision f32"):
        archs.resolve("vulkan", "f64")
    monkeypatch.setattr(archs, "vulkan_device", lambda: none)
    with pytest.raises(ConfigError, match="--arch gpu: neither CUDA nor Vulkan"):
        archs.resolve("gpu", "f64")
    with pytest.raises(ConfigError, match="--arch vulkan: Vulkan is not available"):
        archs.resolve("vulkan", "f32")
