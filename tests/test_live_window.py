"""The real live window under Xvfb with software Vulkan: a few frames, a few switches, a screenshot."""
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from tisph.render.detect import vulkan_status

SCRIPT = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from tisph import backend
    backend.init("cpu", "f64")
    from tisph.config import settings_from_dict
    sys.path.insert(0, sys.argv[2])
    from test_live import SLOSH
    from tisph.live.controller import Controller
    from tisph.live.window import LiveWindow
    import threading
    c = Controller(settings_from_dict(SLOSH))
    w = LiveWindow(c)
    times, threads, advance = [], set(), c.advance
    def recorded(*args, **kwargs):
        threads.add("main" if threading.current_thread() is threading.main_thread() else "other")
        return advance(*args, **kwargs)
    c.advance = recorded
    frames = [0]
    w.overlapping = lambda: frames[0] >= 18  # WCSPH takes turns; then beside show(), as DFSPH does
    for k in range(30):
        frames[0] = k
        w.join()  # the steps beside the last show(): the controller is ours again
        if k == 3: c.set_model("kernel", "cubic")
        if k == 6: c.colour = "vorticity"
        if k == 9: c.set_number("alpha", 0.1)
        if k == 12: c.colour = "pressure"
        t0 = time.perf_counter()
        w.frame()
        if k == 29: w.save(Path(sys.argv[1]))
        w.show()
        times.append(time.perf_counter() - t0)
    w.join()
    print("ok", c.solver.status, c.solver.steps, c.models()["kernel"], 1.0 / (sum(times[15:]) / 15),
          ",".join(sorted(threads)))
""")


def on_a_virtual_screen(args: list[str], cwd) -> subprocess.CompletedProcess:
    """Run this Python with `args` under Xvfb; skip where GGUI has no working Vulkan."""
    from conftest import skip_or_fail

    if shutil.which("xvfb-run") is None:
        skip_or_fail("xvfb-run (Debian's xvfb) is not installed")
    ok, why = vulkan_status("cpu")
    if not ok:
        skip_or_fail(f"no working Vulkan for GGUI: {why}")
    return subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1400x900x24", sys.executable, *args],
                          capture_output=True, text=True, timeout=300, cwd=cwd)


def test_live_window_runs_switches_and_saves_a_screenshot(tmp_path):
    shot = tmp_path / "live.png"
    done = on_a_virtual_screen(["-c", SCRIPT, str(shot), os.path.dirname(__file__)], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    last = done.stdout.strip().splitlines()[-1].split()
    assert last[:2] == ["ok", "ok"] and int(last[2]) > 0 and last[3] == "cubic"
    assert last[5] == "main,other"  # taking turns, then beside show() in a thread (`tisph.live.pacing`)
    print(f"live window: {float(last[4]):.1f} frames/s after compilation")
    import imageio.v3 as iio

    image = iio.imread(shot)
    assert image.shape[:2] == (784, 1280)
    tank = image[: int(0.7 * 784), : int(0.7 * 1280), :3].astype(int)
    assert (tank.std(axis=(0, 1)) > 10).all()  # particles drawn, not a blank canvas
    panel = image[:, int(0.72 * 1280):, :3]
    assert panel.mean() < 128  # the dark widget panels are there
    from tisph.live import window as lw

    W, H = lw.SIZE
    rgb = image[..., :3].astype(int)
    # No text in the panel's right padding (the old legend ran on to the edge, "grey lin").
    rows = rgb[:, int(lw.PANEL_X * W) + 3].max(axis=1) < 100  # rows covered by a panel
    assert rows.mean() > 0.95
    edge = rgb[rows, W - 2 - lw.PAD_PX: W - 2]
    assert not (edge.min(axis=2) > 200).any(), "text runs into the panel's right edge"

    def near(pixels, colour):
        return (np.abs(pixels - np.array(colour) * 255).max(axis=-1) <= 12).sum()

    x0, y0, x1, y1 = lw.PLOT_AREA
    plot = rgb[int(H * (1 - y1)): int(H * (1 - y0)), int(W * x0): int(W * x1)]
    zero = rgb[round(H * (1 - (y0 + y1) / 2)) - 2: round(H * (1 - (y0 + y1) / 2)) + 2, int(W * x0): int(W * x1)]
    assert near(zero, lw.AXIS_COLOUR) > 0.5 * zero.shape[1]  # the zero line, in its own dark grey
    assert near(plot, lw.LINEAR_COLOUR) > 100 and near(plot, lw.SPH_COLOUR) > 100  # both curves drawn
    assert near(zero, lw.LINEAR_COLOUR) < 0.5 * zero.shape[1]  # the zero line is not the linear grey


def test_live_command_without_a_display_says_so_in_one_line(tmp_path, capsys, monkeypatch):
    from tisph.cli import main

    from conftest import SCENES

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    ok, _ = vulkan_status("cpu")
    code = main(["live", str(SCENES / "still_tank.toml"), "--dp", "0.05"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert ("no display" in err[0]) if ok else ("Vulkan" in err[0])


@pytest.mark.parametrize("argv, words", [
    (["--fps", "0"], ["--fps"]),
    (["--frames", "0"], ["--frames"]),
    (["--screenshot", "x.png"], ["--screenshot", "--frames"]),
    (["--set", "physics.kernel=gauss"], ["physics.kernel", "'cubic'"]),
])
def test_live_command_bad_options(argv, words, capsys):
    from tisph.cli import main

    from conftest import SCENES

    code = main(["live", str(SCENES / "still_tank.toml"), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    for w in words:
        assert w in err[0]


def test_live_command_opens_the_window_and_saves_the_last_frame(tmp_path):
    from conftest import SCENES

    shot = tmp_path / "last.png"
    done = on_a_virtual_screen(["-m", "tisph", "live", str(SCENES / "sloshing_v1.toml"), "--dp", "0.05",
                                "--frames", "8", "--screenshot", str(shot)], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    import imageio.v3 as iio

    assert iio.imread(shot).shape[:2] == (784, 1280)
