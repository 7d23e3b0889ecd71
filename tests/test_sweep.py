"""`tisph sweep` end to end on tiny runs: table, charts, resume without rerunning, Dask, bad input."""
import csv
import json
import shutil
import struct

import pytest

import tisph.sweep as engine
from tisph.cli import main
from tisph.config import PARAMS, ConfigError
from tisph.files import source_hash
from tisph.sweep_plan import parse_vary, plan, toml_value

from conftest import SCENES

SCENE = SCENES / "sloshing_v1.toml"
TINY = ["--t-end", "0.05", "--set", "output.snapshot_interval=0", "--set", "output.checkpoint_interval=0"]


def sweep(*args):
    return main(["sweep", str(SCENE), *TINY, *map(str, args)])


def table(out):
    with open(out / "sweep.csv") as f:
        return list(csv.DictReader(f))


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", path
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    assert sweep("--vary", "resolution.dp=0.05,0.04", "--workers", "2", "--out", out) == 0
    return out


def test_sweep_writes_one_row_per_case_and_the_charts(swept):
    rows = table(swept)
    assert [r["resolution.dp"] for r in rows] == ["0.05", "0.04"]
    for r in rows:
        assert r["status"] == "ok" and r["ran_now"] == "True"
        assert int(r["particles"]) > 500 and int(r["steps"]) > 100 and float(r["wall_s"]) > 0
        assert float(r["particle_steps_per_s"]) == pytest.approx(
            int(r["particles"]) * int(r["steps"]) / float(r["wall_s"]), rel=1e-6)
        assert r["reference"] == "linear solution"  # variation 1 without baffle: the linear solution
        assert 0 < float(r["rms"]) < 0.01 and float(r["peak"]) >= float(r["rms"])  # m, over t in [0, 0.05]
        assert 0 <= float(r["ks"]) <= 1
        summary = json.loads((swept / "cases" / r["case"] / "summary.json").read_text())
        assert summary["dp"] == float(r["resolution.dp"]) and summary["t_end_requested"] == 0.05
    assert rows[0]["case"] != rows[1]["case"]
    w, h = png_size(swept / "speed_accuracy.png")
    assert w > 400 and h > 300
    png_size(swept / "probes.png")


def test_resume_reruns_only_the_missing_case(swept, tmp_path):
    out = tmp_path / "resumed"
    shutil.copytree(swept, out)
    before = {r["case"]: (out / "cases" / r["case"] / "summary.json").stat().st_mtime_ns for r in table(out)}
    gone, kept = list(before)
    shutil.rmtree(out / "cases" / gone)
    assert sweep("--vary", "resolution.dp=0.05,0.04", "--workers", "2", "--out", out) == 0
    rows = {r["case"]: r for r in table(out)}
    assert rows[gone]["ran_now"] == "True" and rows[gone]["status"] == "ok"
    assert rows[kept]["ran_now"] == "False"
    assert (out / "cases" / kept / "summary.json").stat().st_mtime_ns == before[kept]  # not rerun


def test_a_case_of_other_code_is_not_reused(swept, tmp_path, monkeypatch):
    """The code's source hash is part of a case's id, and a finished case whose summary.json records
    another hash (a run of other code) runs again; the other case is reused."""
    a = plan(SCENE, {}, [("resolution.dp", [0.05])], tmp_path, "cpu", "f64")[0]
    b = plan(SCENE, {}, [("resolution.dp", [0.05])], tmp_path, "cpu", "f64", source="0" * 16)[0]
    assert a.source == source_hash() and b.source == "0" * 16 and a.id != b.id and a.dir != b.dir
    out = tmp_path / "other_code"
    shutil.copytree(swept, out)
    other, kept = (out / "cases" / r["case"] for r in table(out))
    summary = json.loads((other / "summary.json").read_text())
    assert len(summary["source_hash"]) == 16
    (other / "summary.json").write_text(json.dumps({**summary, "source_hash": "0" * 16}))
    ran = []
    monkeypatch.setattr(engine, "run_local", lambda jobs, workers, done: ran.extend(j["dir"] for j in jobs))
    assert sweep("--vary", "resolution.dp=0.05,0.04", "--workers", "2", "--out", out) == 1  # it did not run here
    assert ran == [str(other)]
    assert {r["case"]: r["ran_now"] for r in table(out)} == {other.name: "False", kept.name: "False"}


def test_finest_and_csv_references_score_cached_runs(swept, tmp_path):
    out = tmp_path / "again"
    shutil.copytree(swept, out)
    assert sweep("--vary", "resolution.dp=0.05,0.04", "--reference", "finest", "--out", out) == 0
    rows = table(out)
    assert all(r["ran_now"] == "False" for r in rows)  # nothing rerun for another reference
    fine, coarse = rows[1], rows[0]
    assert fine["reference"] == "self" and float(fine["rms"]) == 0.0
    assert coarse["reference"].startswith("finest run (dp=0.04)") and float(coarse["rms"]) > 0
    probes = out / "cases" / coarse["case"] / "probes.csv"
    assert sweep("--vary", "resolution.dp=0.05,0.04", "--reference", probes, "--column", "eta", "--out", out) == 0
    assert float(table(out)[0]["rms"]) == 0.0 and float(table(out)[1]["rms"]) > 0


def test_dask_runs_the_cases_on_a_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        assert sweep("--vary", "resolution.dp=0.05", "--scheduler", cluster.scheduler_address, "--out", out) == 0
    (row,) = table(out)
    assert row["status"] == "ok" and row["ran_now"] == "True"
    assert (out / "cases" / row["case"] / "probes.csv").exists()


@pytest.mark.parametrize("args, words", [
    (["--vary", "physics.alfa=0.1,0.2"], ["--vary physics.alfa", "did you mean 'physics.alpha'"]),
    (["--vary", "resolution.dp=0.04,abc"], ["--vary", "resolution.dp", "'abc'", "a number in (0, inf)"]),
    (["--vary", "physics.kernel=wendland,gauss"], ["--vary", "physics.kernel", "'wendland', 'cubic'"]),
    (["--vary", "resolution.dp"], ["--vary 'resolution.dp'", "SECTION.KEY=V1,V2"]),
    (["--vary", "resolution.dp=0.04,,0.03"], ["--vary", "no empty value"]),
    (["--vary", "resolution.dp=0.04,0.04"], ["--vary resolution.dp", "given twice"]),
    (["--vary", "resolution.dp=0.04", "--dp", "0.03"], ["--vary resolution.dp", "one place"]),
    (["--vary", "resolution.dp=0.5"], ["--vary case resolution.dp=0.5", "fewer than 4 particles"]),
    (["--reference", "finest"], ["--reference finest", "--vary resolution.dp"]),
    (["--reference", "nope.csv"], ["--reference nope.csv", "auto, linear, finest"]),
    (["--column", "wave"], ["--column 'wave'", "eta, p_wall, p_low"]),
    (["--metric", "mae"], ["--metric 'mae'", "rms, rms_rel, peak, ks"]),
    (["--workers", "0"], ["--workers 0"]),
    (["--arch", "tpu"], ["--arch 'tpu'", "cpu, cuda"]),
    (["--window", "2,1"], ["--window '2,1'"]),
])
def test_bad_input_is_one_line_exit_2_and_runs_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "sw"
    assert sweep(*args, "--out", out) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()


def test_missing_reference_column(tmp_path, capsys):
    ref = tmp_path / "ref.csv"
    ref.write_text("t,height\n0,0\n1,0.1\n")
    assert sweep("--reference", ref, "--column", "eta", "--out", tmp_path / "sw") == 2
    err = capsys.readouterr().err.strip()
    assert "--column 'eta': not a column of" in err and "t, height" in err and "\n" not in err
    assert not (tmp_path / "sw").exists()


@pytest.mark.parametrize("param", [p for p in PARAMS if p.choices], ids=lambda p: p.key)
def test_every_model_switch_can_be_varied(param, tmp_path):
    """Any word-valued key (physics.turbulence too, once declared) sweeps over all its choices."""
    key, values = parse_vary(f"{param.key}={','.join(param.choices)}")
    assert key == param.key and values == list(param.choices)
    if param.key == "motion.type":
        return  # 'file' needs a motion file
    cases = plan(SCENE, {}, [(key, values)], tmp_path, "cpu", "f64")
    assert [c.settings[key] for c in cases] == list(param.choices)
    assert len({c.id for c in cases}) == len(cases)  # each its own directory


def test_case_ids_follow_the_settings_not_the_spelling(tmp_path):
    a = plan(SCENE, {"physics.alpha": 0.02}, [("resolution.dp", [0.05])], tmp_path, "cpu", "f64")
    b = plan(SCENE, {}, [("physics.alpha", [0.02]), ("resolution.dp", [0.05])], tmp_path, "cpu", "f64")
    assert a[0].id == b[0].id
    assert plan(SCENE, {}, [("resolution.dp", [0.05])], tmp_path, "cpu", "f32")[0].id != a[0].id
    assert toml_value(True) == "true" and toml_value(1e-6) == "1e-06" and toml_value("sps") == '"sps"'
    with pytest.raises(ConfigError):
        parse_vary("probes.x=1")
