"""Outputs a user can trust: HDF5 round trip, XDMF, resume, interrupted and killed runs."""
import csv
import json
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import shutil

import h5py
import numpy as np
import pytest

from tisph.cli import main
from tisph.snapshots import SnapshotError, SnapshotWriter, load_checkpoint, read_snapshots, write_xdmf

from conftest import ROOT, SCENES

SCENE = SCENES / "still_tank.toml"
FAST = ["--dp", "0.02", "--set", "output.snapshot_interval=0.02", "--set", "output.checkpoint_interval=0.05"]


def test_hdf5_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    meta = {"version": "0.1.0", "scene": "[tank]\nlength = 1.0\n", "dp": 0.01, "n_particles": 50}
    frames = []
    w = SnapshotWriter(tmp_path, meta)
    for k in range(3):
        data = {"x": rng.normal(size=(50, 2)), "v": rng.normal(size=(50, 2)), "rho": rng.normal(size=50),
                "p": rng.normal(size=50), "kind": rng.integers(-1, 3, 50).astype(np.int8),
                "id": np.arange(50, dtype=np.int32)}
        w.write(0.1 * k, 10 * k, 0.01 * k, data)
        frames.append(data)
    assert not (tmp_path / "snapshots.h5").exists()  # the final name only once complete
    w.close()
    assert not (tmp_path / "snapshots.h5.part").exists()
    back = read_snapshots(tmp_path / "snapshots.h5")
    for key, value in meta.items():
        assert back["attrs"][key] == value
    assert len(back["snapshots"]) == 3
    for k, (attrs, arrays) in enumerate(back["snapshots"]):
        assert attrs["t"] == 0.1 * k and attrs["step"] == 10 * k and attrs["tank_x"] == 0.01 * k
        for name, a in frames[k].items():
            np.testing.assert_array_equal(arrays[name], a)
            assert arrays[name].dtype == a.dtype
    with h5py.File(tmp_path / "snapshots.h5") as f:
        ds = f["snapshots/000000/x"]
        assert ds.compression == "gzip" and ds.chunks is not None


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """One finished run to t = 0.04 s (snapshots at 0, 0.02, 0.04), for the tests that only read
    it; a test that changes it works on a copy."""
    out = tmp_path_factory.mktemp("short") / "r"
    assert main(["run", str(SCENE), "--out", str(out), "--t-end", "0.04", *FAST]) == 0
    return out


def test_xdmf_parses_and_names_datasets_that_exist(short_run):
    h5 = short_run / "snapshots.h5"
    root = ET.parse(short_run / "snapshots.xdmf").getroot()
    grids = root.findall("./Domain/Grid/Grid")
    times = [float(g.find("Time").get("Value")) for g in grids]
    with h5py.File(h5) as f:
        snaps = sorted(f["snapshots"])
        assert len(grids) == len(snaps) == 3
        assert times == pytest.approx([f["snapshots"][s].attrs["t"] for s in snaps])
        refs = [d.text for d in root.iter("DataItem") if d.get("Format") == "HDF"]
        assert len(refs) == 3 * 7
        for ref in refs:
            file, dataset = ref.split(":", 1)
            assert file == "snapshots.h5" and dataset in f, ref
            n = int(grids[0].find("Topology").get("NumberOfElements"))
            assert f[dataset].shape[0] == n


def rows(path):
    with open(path) as f:
        return list(csv.reader(f))


def test_resume_equals_uninterrupted(tmp_path, short_run):
    whole, split = tmp_path / "whole", tmp_path / "split"
    assert main(["run", str(SCENE), "--out", str(whole), "--t-end", "0.08", *FAST]) == 0
    shutil.copytree(short_run, split)  # a run stopped at 0.04 s
    assert main(["run", "--resume", str(split), "--t-end", "0.08"]) == 0
    a, b = rows(whole / "probes.csv"), rows(split / "probes.csv")
    assert len(a) > 8
    assert a == b  # CPU: identical to the last printed digit
    sa, sb = read_snapshots(whole / "snapshots.h5"), read_snapshots(split / "snapshots.h5")
    assert len(sa["snapshots"]) == len(sb["snapshots"]) == 5
    np.testing.assert_array_equal(sa["snapshots"][-1][1]["x"], sb["snapshots"][-1][1]["x"])
    summary = json.loads((split / "summary.json").read_text())
    assert summary["resumed"] and summary["status"] == "ok" and summary["t_end"] >= 0.08


def start(out, *extra):
    return subprocess.Popen([sys.executable, "-m", "tisph", "run", str(SCENE), "--out", str(out),
                             "--t-end", "20", *FAST, *extra], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def wait_for_rows(path, n, proc, timeout=300):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if path.exists() and len(path.read_text().splitlines()) > n:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    raise AssertionError("no probe rows appeared")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_writes_checkpoint_and_summary_and_resumes(tmp_path, sig):
    out = tmp_path / "run"
    proc = start(out)
    wait_for_rows(out / "probes.csv", 5, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert "--resume" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    state, run_state, _ = load_checkpoint(out / "checkpoint.h5")
    assert state["t"] == pytest.approx(summary["t_end"])
    assert (out / "snapshots.h5").exists() and not (out / "snapshots.h5.part").exists()
    table = rows(out / "probes.csv")
    assert float(table[-1][0]) == pytest.approx(state["t"], abs=0.011)
    # and the run goes on from there
    assert main(["run", "--resume", str(out), "--t-end", str(round(state["t"] + 0.02, 6))]) == 0
    resumed = rows(out / "probes.csv")
    assert resumed[: len(table)] == table and len(resumed) > len(table)


def test_sigkill_leaves_a_readable_csv_and_no_final_names(tmp_path):
    out = tmp_path / "run"
    proc = start(out)
    wait_for_rows(out / "probes.csv", 4, proc)
    proc.kill()
    proc.communicate(timeout=60)
    table = rows(out / "probes.csv")
    assert table[0][:2] == ["t", "tank_x"] and len(table) >= 5
    assert all(len(r) == len(table[0]) for r in table)
    assert all(np.isfinite(float(v)) for r in table[1:] for v in r)
    assert not (out / "summary.json").exists() and not (out / "snapshots.h5").exists()
    # the periodic checkpoint it left is complete, so the run can go on
    if (out / "checkpoint.h5").exists():
        load_checkpoint(out / "checkpoint.h5")


@pytest.mark.parametrize("content", [b"", b"not hdf5 at all", None])
def test_truncated_or_foreign_files_are_clear_errors(tmp_path, capsys, content, short_run):
    run_dir = tmp_path / "r"
    run_dir.mkdir()
    target = run_dir / "checkpoint.h5"
    if content is None:  # a valid HDF5 file that is not ours
        with h5py.File(target, "w") as f:
            f["data"] = np.arange(3)
    else:
        target.write_bytes(content)
    for argv in (["run", "--resume", str(run_dir)], ["inspect", str(target)]):
        assert main(argv) == 2
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(err) == 1 and "checkpoint.h5" in err[0] and "Traceback" not in err[0]
    # a real snapshot file cut short
    good = (short_run / "snapshots.h5").read_bytes()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(good[: len(good) // 2])
    assert main(["inspect", str(cut)]) == 2
    assert "cut.h5" in capsys.readouterr().err


def test_inspect_prints_times_counts_and_fields(short_run, capsys):
    capsys.readouterr()
    assert main(["inspect", str(short_run / "snapshots.h5")]) == 0
    text = capsys.readouterr().out
    assert "snapshots: 3" in text and "times: 0 .. 0.04" in text and "rho float64" in text
    assert "still_tank" in text


def test_xdmf_rewritten_from_file(tmp_path):
    w = SnapshotWriter(tmp_path, {"version": "x"})
    w.write(0.0, 0, 0.0, {"x": np.zeros((2, 2)), "v": np.zeros((2, 2)), "rho": np.ones(2), "p": np.zeros(2),
                          "kind": np.zeros(2, np.int8), "id": np.arange(2, dtype=np.int32)})
    w.close()
    path = write_xdmf(tmp_path / "snapshots.h5")
    assert ET.parse(path).getroot().tag == "Xdmf"
    with pytest.raises(SnapshotError):
        read_snapshots(tmp_path / "nothing.h5")
