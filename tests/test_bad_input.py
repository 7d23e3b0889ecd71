"""Every way a scene or a command can be wrong: one line naming it, exit status 2, nothing written."""
import os

import pytest

from tisph import archs
from tisph.cli import main

BASE = """
[tank]
length = 0.4
height = 0.3

[fluid]
depth = 0.2

[resolution]
dp = 0.02

[motion]
type = "sinusoid"
amplitude = 0.01
period = 0.5

[[probes]]
name = "eta"
type = "elevation"
x = 0.1
"""


def edit(old, new):
    assert old in BASE
    return BASE.replace(old, new, 1)


SCENE_CASES = {
    "not toml": ("this is not a scene", ["not valid TOML"]),
    "syntax error": (edit("length = 0.4", "length = "), ["not valid TOML", "line 3"]),
    "unknown section": (BASE + "\n[tnak]\nx = 1\n", ["[tnak]", "did you mean 'tank'"]),
    "unknown key": (edit("depth = 0.2", "depht = 0.2"), ["fluid.depht", "did you mean 'fluid.depth'"]),
    "wrong type": (edit("length = 0.4", 'length = "long"'), ["tank.length", "'long'", "a number"]),
    "missing key": (edit("depth = 0.2", ""), ["missing required key fluid.depth"]),
    "missing amplitude": (edit("amplitude = 0.01", ""), ["motion.amplitude", "sinusoid"]),
    "dp zero": (edit("dp = 0.02", "dp = 0.0"), ["resolution.dp", "(0, inf)"]),
    "dp negative": (edit("dp = 0.02", "dp = -0.01"), ["resolution.dp", "-0.01"]),
    "dp too large": (edit("dp = 0.02", "dp = 0.1"), ["resolution.dp", "fewer than 4 particles deep"]),
    "dp too small": (edit("dp = 0.02", "dp = 1e-6"), ["resolution.dp", "GiB"]),
    "water deeper than tank": (edit("depth = 0.2", "depth = 0.5"), ["fluid.depth", "deeper than tank.height"]),
    "baffle outside": (BASE + "\n[baffle]\nenabled = true\nx = 0.5\nheight = 0.1\nthickness = 0.04\n",
                       ["baffle.x", "inside the tank"]),
    "baffle too tall": (BASE + "\n[baffle]\nenabled = true\nheight = 0.3\nthickness = 0.04\n",
                        ["baffle.height", "below tank.height"]),
    "baffle too thin": (BASE + "\n[baffle]\nenabled = true\nheight = 0.1\nthickness = 0.01\n",
                        ["baffle.thickness", "thinner than a particle"]),
    "probe outside": (edit("x = 0.1", "x = 0.5"), ["probe 'eta'", "outside the tank"]),
    "amplitude negative": (edit("amplitude = 0.01", "amplitude = -0.01"), ["motion.amplitude", "-0.01"]),
    "periodic with motion": (BASE + "\n[domain]\nperiodic_x = true\n", ["domain.periodic_x", "motion.type"]),
    "periodic too short": (edit('type = "sinusoid"', 'type = "none"').replace("length = 0.4", "length = 0.1")
                           + "\n[domain]\nperiodic_x = true\n", ["domain.periodic_x", "tank.length", "4 cells"]),
    "unknown turbulence": (BASE + '\n[physics]\nturbulence = "les"\n', ["physics.turbulence", "'sps'"]),
    "period zero": (edit("period = 0.5", "period = 0.0"), ["motion.period", "(0, inf)"]),
    "period negative": (edit("period = 0.5", "period = -1.0"), ["motion.period", "-1"]),
    "motion file missing": (edit('type = "sinusoid"', 'type = "file"\nfile = "nowhere.csv"'),
                            ["motion.file", "nowhere.csv", "cannot read"]),
    "motion file unsorted": (edit('type = "sinusoid"', 'type = "file"\nfile = "unsorted.csv"'),
                             ["motion.file", "increase"]),
    "motion file not numeric": (edit('type = "sinusoid"', 'type = "file"\nfile = "words.csv"'),
                                ["motion.file", "not numeric"]),
    "cfl zero": (BASE + "\n[time]\ncfl = 0.0\n", ["time.cfl", "(0, 1]"]),
    "cfl above one": (BASE + "\n[time]\ncfl = 1.5\n", ["time.cfl", "1.5"]),
    "unknown model": (BASE + '\n[physics]\nkernel = "gaussian"\n', ["physics.kernel", "'wendland', 'cubic'"]),
    "misspelt model": (BASE + '\n[physics]\neos = "tiat"\n', ["physics.eos", "did you mean 'tait'"]),
    "alpha negative": (BASE + "\n[physics]\nalpha = -0.1\n", ["physics.alpha", "[0, inf)"]),
    "delta negative": (BASE + "\n[physics]\ndelta = -0.1\n", ["physics.delta", "[0, inf)"]),
}


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    return code, [line for line in err.splitlines() if line.strip()]


@pytest.mark.parametrize("case", sorted(SCENE_CASES))
def test_bad_scene(case, tmp_path, capsys):
    text, words = SCENE_CASES[case]
    (tmp_path / "unsorted.csv").write_text("0 0\n1 0.1\n0.5 0.2\n")
    (tmp_path / "words.csv").write_text("t x\n0 0\n1 zero\n")
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    code, lines = run_cli(capsys, "run", scene, "--out", out)
    assert code == 2
    assert len(lines) == 1, lines
    assert "scene.toml" in lines[0] or "motion.file" in lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()


def good_scene(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(BASE)
    return scene


COMMAND_CASES = {
    "unknown option": (["--bogus"], ["--bogus"]),
    "unknown --set key": (["--set", "physics.alfa=0.1"], ["physics.alfa", "did you mean 'physics.alpha'"]),
    "--set without value": (["--set", "physics.alpha"], ["--set", "section.key=value"]),
    "--set bad value": (["--set", "time.cfl=2"], ["time.cfl"]),
    "--t-end negative": (["--t-end", "-1"], ["time.t_end", "-1"]),
    "--dp not a number": (["--dp", "fine"], ["--dp", "'fine'"]),
    "unknown arch": (["--arch", "tpu"], ["--arch", "'tpu'", "cpu, cuda"]),
    "unknown precision": (["--precision", "f16"], ["--precision", "f64, f32"]),
}


@pytest.mark.parametrize("case", sorted(COMMAND_CASES))
def test_bad_command(case, tmp_path, capsys):
    args, words = COMMAND_CASES[case]
    out = tmp_path / "out"
    code, lines = run_cli(capsys, "run", good_scene(tmp_path), "--out", out, *args)
    assert code == 2 and len(lines) == 1, lines
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()


@pytest.mark.skipif(archs.cuda_available(), reason="this machine has CUDA")
def test_cuda_where_absent_says_so_and_points_to_cpu(tmp_path, capsys):
    out = tmp_path / "out"
    code, lines = run_cli(capsys, "run", good_scene(tmp_path), "--out", out, "--arch", "cuda")
    assert code == 2 and len(lines) == 1
    assert "CUDA is not available" in lines[0] and "--arch cpu works" in lines[0]
    assert not out.exists()


def test_missing_scene_and_no_subcommand(tmp_path, capsys):
    code, lines = run_cli(capsys, "run", tmp_path / "nope.toml", "--out", tmp_path / "o")
    assert code == 2 and "no such scene file" in lines[0]
    code, lines = run_cli(capsys)
    assert code == 2 and len(lines) == 1


def test_output_path_that_is_a_file_or_under_a_file(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("keep me")
    for out in (f, f / "sub"):
        code, lines = run_cli(capsys, "run", good_scene(tmp_path), "--out", out)
        assert code == 2 and len(lines) == 1 and "not a directory" in lines[0]
    assert f.read_text() == "keep me"


def test_output_path_not_writable(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(os, "access", lambda path, mode: False)  # root may write anywhere: pretend
    code, lines = run_cli(capsys, "run", good_scene(tmp_path), "--out", tmp_path / "out")
    assert code == 2 and "not writable" in lines[0]
    assert not (tmp_path / "out").exists()


def test_output_directory_holding_a_run_is_kept(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    code, lines = run_cli(capsys, "run", good_scene(tmp_path), "--out", out)
    assert code == 2 and "already holds a run" in lines[0] and "--force" in lines[0]
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "{}"
