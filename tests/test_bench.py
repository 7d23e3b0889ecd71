"""`tisph bench` on a tiny scene: every figure present and consistent (never the speed itself)."""
import pytest

from tisph.bench import PHASES, bench_one
from tisph.cli import main

from conftest import SCENES


def test_bench_one_reports_throughput_phases_and_memory():
    r = bench_one(str(SCENES / "still_tank.toml"), 0.05, 5)
    assert r["particles"] > 200 and r["steps"] == 5 and r["dt_mean"] > 0
    assert r["particle_steps_per_s"] == pytest.approx(r["particles"] / (r["step_ms"] / 1e3))
    assert r["step_ms_one_by_one"] > 0  # the same steps taken with `step`, for the ratio
    # a step is at least its four stages' launches one by one, and fewer launches several a launch
    assert r["launches_per_step_one_by_one"] >= 4 > r["launches_per_step"] > 0
    assert set(r["phases_ms_per_step"]) == set(PHASES) | {"probes", "output"}
    assert all(v >= 0 for v in r["phases_ms_per_step"].values())
    assert r["phases_ms_per_step"]["forces"] > 0 and r["phases_ms_per_step"]["neighbour_search"] >= 0
    assert 0 <= r["sorts_per_step"] <= 0.5  # still water: the cells of one sort serve many steps
    assert sum(r["phase_share"].values()) == pytest.approx(1.0)
    assert r["per_call_ms"]["output"] > 0 and r["phases_ms_per_step"]["output"] == 0  # no snapshots in the scene
    assert r["peak_rss_bytes"] > 10 * 2 ** 20 and 100 < r["bytes_per_particle"] < 2000
    assert r["compile_s"] >= 0 and r["models"]["physics.kernel"] == "wendland"


def test_bench_one_under_dfsph_times_the_solves():
    r = bench_one(str(SCENES / "still_tank.toml"), 0.05, 5, overrides={"time.scheme": "dfsph"})
    assert r["scheme"] == "dfsph" and r["steps"] == 5
    assert r["sim_s_per_wall_s"] == pytest.approx(r["dt_mean"] / (r["step_ms"] / 1e3))
    assert r["phases_ms_per_step"]["pressure_solve"] > 0 and r["phases_ms_per_step"]["forces"] > 0
    assert r["dt_mean"] > 1e-3  # the flow's time step: WCSPH's is ~1e-4 s here
    assert sum(r["phase_share"].values()) == pytest.approx(1.0)


@pytest.mark.parametrize("args, words", [
    (["--steps", "0"], "--steps 0"),
    (["--set", "resolution.dp=0.01"], "--dp DP"),
    (["--dp", "-1"], "resolution.dp"),
    (["--arch", "tpu"], "--arch"),
])
def test_bench_bad_input(capsys, args, words):
    assert main(["bench", str(SCENES / "still_tank.toml"), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err
