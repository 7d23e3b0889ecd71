"""`tisph run --render`, `tisph compare`, `tisph doctor`: files written, resume, one-line errors."""
import json

import numpy as np
import pytest
from PIL import Image

from tisph.cli import main

from conftest import SCENES
from test_cli import tisph

SCENE = SCENES / "sloshing_v1.toml"
TINY = ["--dp", "0.04", "--set", "output.snapshot_interval=0.05", "--set", "output.checkpoint_interval=0.05"]


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """A tiny sloshing run to t = 0.1 s with velocity frames at 20 fps, then resumed to 0.15 s."""
    out = tmp_path_factory.mktemp("render") / "run"
    first = tisph("run", SCENE, "--out", out, "--t-end", "0.1", *TINY, "--render", "velocity", "--fps", "20")
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    frames_first = sorted(p.name for p in (out / "frames").glob("*.png"))
    second = main(["run", "--resume", str(out), "--t-end", "0.15"])  # in-process: no second start-up
    return out, first, summary, frames_first, second


def test_run_render_writes_frames_and_a_movie(rendered):
    out, first, summary, frames, _ = rendered
    assert first.returncode == 0, first.stderr
    assert frames == ["frame_00000.png", "frame_00001.png", "frame_00002.png"]  # t = 0, 0.05, 0.1
    r = summary["render"]
    assert r["quantity"] == "velocity" and r["fps"] == 20 and r["frames"] == 3 and r["movie"] == "movie.mp4"
    assert r["renderer"] in ("ggui", "fallback") and r["render_s"] > 0
    assert json.loads(first.stdout.strip().splitlines()[-1])["frames"] == 3


def test_resumed_run_carries_on_with_the_frames(rendered):
    import imageio.v2 as imageio

    out, _, _, _, second = rendered
    assert second == 0
    names = sorted(p.name for p in (out / "frames").glob("*"))
    assert names == [f"frame_{k:05d}.png" for k in range(4)] + ["render.json"]  # no .part left behind
    meta = json.loads((out / "frames" / "render.json").read_text())
    assert [f["k"] for f in meta["frames"]] == [0, 1, 2, 3] and meta["quantity"] == "velocity"
    times = [f["t"] for f in meta["frames"]]
    assert all(k / 20 <= t < k / 20 + 0.01 for k, t in enumerate(times))  # frame k: first step at or past k / fps
    sizes = {Image.open(out / "frames" / n).size for n in names[:-1]}
    assert len(sizes) == 1
    (w, h), = sizes
    assert w % 16 == 0 and h % 16 == 0
    movie = [np.asarray(f) for f in imageio.get_reader(out / "movie.mp4", format="FFMPEG")]
    assert len(movie) == 4 and movie[0].shape == (h, w, 3)
    assert not list(out.glob("*.part"))
    assert json.loads((out / "summary.json").read_text())["render"]["frames"] == 4


def test_compare_a_finished_run_with_a_scene(rendered, tmp_path, capsys):
    out, *_ = rendered
    png = tmp_path / "cmp.png"
    assert main(["compare", str(out), str(SCENE), "--at", "0.1", "--dp", "0.04", "--color", "vorticity",
                 "--out", str(png), "--renderer", "fallback"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    lo, hi = info["range"]
    assert info["renderer"] == "fallback"
    assert lo == -hi and hi > 0 and info["t"][0] == pytest.approx(0.1, abs=0.01) and info["t"][1] >= 0.1
    image = Image.open(png)
    single = Image.open(out / "frames" / "frame_00000.png")
    assert image.size[1] == single.size[1] and image.size[0] > 1.7 * single.size[0]  # two panels, one bar
    # (the frames came from the automatic choice, GGUI here: the fallback's layout is the same)
    assert not list(tmp_path.glob("*.part"))


def test_doctor_reports_archs_and_renderer(capsys):
    assert main(["doctor"]) == 0
    said = capsys.readouterr().out
    assert "arch cpu: works" in said and "arch cuda:" in said
    assert "renderer on cpu: " in said and "video: " in said


def run_dir_without_snapshots(tmp_path):
    d = tmp_path / "half"
    d.mkdir()
    (d / "snapshots.h5.part").write_bytes(b"")
    return d


@pytest.mark.parametrize("argv, words", [
    (["run", str(SCENE), "--out", "{out}", "--render", "speed"], "--render 'speed'"),
    (["run", str(SCENE), "--out", "{out}", "--render", "velocity", "--fps", "0"], "--fps 0"),
    (["run", str(SCENE), "--out", "{out}", "--fps", "30"], "--fps: only with --render"),
    (["run", str(SCENE), "--out", "{out}", "--render", "vorticity", "--color-max", "-1"], "--color-max"),
    (["run", str(SCENE), "--out", "{out}", "--render", "velocity", "--renderer", "opengl"], "--renderer 'opengl'"),
    (["compare", str(SCENE), str(SCENE), "--out", "{out}.png"], "--at"),
    (["compare", str(SCENE), str(SCENE), "--at", "1", "--out", "{out}.jpg"], ".png"),
    (["compare", str(SCENE), str(SCENE), "--at", "1", "--out", "{out}.png", "--color", "pressure"],
     "--color 'pressure'"),
    (["compare", "nowhere.toml", str(SCENE), "--at", "1", "--out", "{out}.png"], "no such scene file"),
    (["compare", "{half}", str(SCENE), "--at", "1", "--out", "{out}.png"], "still going"),
    (["compare", str(SCENE), str(SCENE), "--at", "1", "--out", "{out}.png", "--set", "physics.alfa=1"],
     "physics.alfa"),
])
def test_bad_picture_input_is_one_line_exit_2(tmp_path, capsys, argv, words):
    out = tmp_path / "out"
    half = run_dir_without_snapshots(tmp_path)
    argv = [a.format(out=out, half=half) for a in argv]
    assert main(argv) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and words in err[0], err
    assert not out.exists() and not list(tmp_path.glob("out*"))


def test_compare_time_outside_the_snapshots(rendered, tmp_path, capsys):
    out, *_ = rendered
    assert main(["compare", str(out), str(out), "--at", "3", "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "snapshots cover t = 0 .. 0.15" in err[0] and "t = 3 s is outside" in err[0]
    assert main(["compare", str(out), str(out), "--at", "0.1", "--dp", "0.02",
                 "--out", str(tmp_path / "x.png")]) == 2
    assert "apply to scene files" in capsys.readouterr().err
    assert main(["compare", str(out), "--at", "0.1", "--out", str(tmp_path / "x.png")]) == 2
    assert "at least two" in capsys.readouterr().err
