"""The CLI contract: files written, one-line errors with exit status 2, nothing written on bad input."""
import csv
import json
import subprocess
import sys

import pytest

from conftest import ROOT, SCENES


def tisph(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tisph", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=600)


def test_run_writes_probes_and_summary(tmp_path):
    out = tmp_path / "run"
    r = tisph("run", SCENES / "sloshing_v1.toml", "--out", out, "--t-end", "0.03", "--dp", "0.04",
              "--set", "output.interval=0.01", "--set", "physics.alpha=0.02")
    assert r.returncode == 0, r.stderr
    with open(out / "probes.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "tank_x", "eta", "p_wall", "p_low"]
    assert len(rows) >= 4  # t = 0 and three intervals
    t = [float(r[0]) for r in rows[1:]]
    assert t[0] == 0.0 and t == sorted(t) and t[-1] >= 0.03 - 1e-9
    assert float(rows[1][1]) == pytest.approx(0.025)  # tank_x = A cos(0)
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scene", "particles_fluid", "particles_boundary", "steps", "t_end", "wall_s", "compile_s",
                "particle_steps_per_s", "status", "arch", "precision", "source_hash"):
        assert key in summary, key
    assert len(summary["source_hash"]) == 16 and int(summary["source_hash"], 16) >= 0  # tisph.files.source_hash
    assert summary["status"] == "ok" and summary["arch"] == "cpu" and summary["precision"] == "f64"
    assert summary["scene"] == "sloshing_v1" and summary["settings"]["physics.alpha"] == 0.02
    n = summary["particles_fluid"] + summary["particles_boundary"]
    assert summary["particle_steps_per_s"] == pytest.approx(n * summary["steps"] / summary["wall_s"])
    # a sort for each probe row at most, and one at the start: the steps reuse their cells
    assert 1 <= summary["neighbour_sorts"] <= summary["output_rows"] + 1 + summary["steps"] // 2
    assert not list(out.glob("*.tmp"))
    # a second run into the same directory is refused, and --force allows it
    again = tisph("run", SCENES / "sloshing_v1.toml", "--out", out, "--t-end", "0.01", "--dp", "0.04")
    assert again.returncode == 2 and "already holds a run" in again.stderr
    forced = tisph("run", SCENES / "sloshing_v1.toml", "--out", out, "--t-end", "0.01", "--dp", "0.04",
                   "--set", "output.snapshot_interval=0", "--force")
    assert forced.returncode == 0, forced.stderr
    assert json.loads((out / "summary.json").read_text())["t_end_requested"] == 0.01
    assert not (out / "snapshots.h5").exists()  # the earlier run's snapshots are gone, not passed off as new


@pytest.mark.parametrize("args, words", [
    (["--set", "physics.alfa=0.1"], "physics.alfa"),
    (["--set", "physics.kernel=gauss"], "physics.kernel"),
    (["--dp", "-1"], "resolution.dp"),
    (["--arch", "tpu"], "--arch"),
    (["--bogus"], "--bogus"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / "run"
    r = tisph("run", SCENES / "still_tank.toml", "--out", out, *args)
    assert r.returncode == 2
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr
    assert not out.exists()


def test_missing_scene_file(tmp_path):
    r = tisph("run", tmp_path / "nope.toml", "--out", tmp_path / "o")
    assert r.returncode == 2 and "no such scene file" in r.stderr


def test_f32_run_agrees_with_f64_on_a_short_run(tmp_path):
    tables = {}
    for precision in ("f64", "f32"):
        out = tmp_path / precision
        r = tisph("run", SCENES / "still_tank.toml", "--out", out, "--t-end", "0.05", "--dp", "0.02",
                  "--precision", precision)
        assert r.returncode == 0, r.stderr
        assert json.loads((out / "summary.json").read_text())["precision"] == precision
        with open(out / "probes.csv") as f:
            tables[precision] = [[float(v) for v in row] for row in list(csv.reader(f))[1:]]
    a, b = tables["f64"], tables["f32"]
    assert len(a) == len(b) or abs(len(a) - len(b)) == 1  # the variable dt may cross an output later
    for ra, rb in zip(a, b):
        for name_col in (3, 4):  # the pressure probes, ~2-3 kPa
            assert rb[name_col] == pytest.approx(ra[name_col], rel=2e-3, abs=5.0)
