"""Every shipped scene loads, and runs a few steps at a coarse spacing with finite probes."""
import math

import pytest

from tisph.config import load_settings

from conftest import SCENES, shared_solver

SCENE_FILES = sorted(p.name for p in SCENES.glob("*.toml"))


def test_the_thesis_scenes_are_shipped():
    for name in ("sloshing_v1", "sloshing_v1_baffle", "sloshing_v2", "sloshing_v2_baffle", "still_tank",
                 "dam_break"):
        assert f"{name}.toml" in SCENE_FILES


@pytest.mark.parametrize("name", SCENE_FILES)
def test_scene_runs_a_few_steps(name):
    own = load_settings(SCENES / name)
    # the tanks at 0.025 m (their baffle one particle thick); a small validation channel at its own dp
    s = load_settings(SCENES / name, {"resolution.dp": 0.025}) if own["tank.length"] > 0.5 else own
    solver = shared_solver(s)
    for _ in range(3):
        assert solver.step(), solver.reason
    values = solver.measure()
    assert len(values) == len(s.probes) > 0
    assert all(math.isfinite(v) for v in values)
    assert 0 < solver.dt < 1e-3


@pytest.mark.parametrize("name", ["sloshing_v1.toml", "sloshing_v2_baffle.toml"])
def test_sloshing_scenes_declare_the_thesis_probes(name):
    s = load_settings(SCENES / name)
    probes = {p.name: p for p in s.probes}
    assert probes["eta"].type == "elevation" and probes["eta"].x == pytest.approx(0.05)
    assert probes["p_wall"].z == pytest.approx(0.4) and probes["p_low"].z == pytest.approx(0.1)
    assert probes["p_wall"].x < 0.02  # at the left wall
    assert s.dp == 0.008 and s["physics.alpha"] == 0.01 and s["physics.delta"] == 0.1
