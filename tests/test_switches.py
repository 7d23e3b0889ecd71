"""Model switches and numbers take effect on a live solver (the ti.static-on-attribute trap)."""
import numpy as np
import pytest

from tisph.config import ConfigError

from conftest import shared_solver


def run_from(solver, saved, steps=40):
    solver.load_state(saved)
    for _ in range(steps):
        assert solver.step()
    return solver.fluid_state()["x"]


@pytest.fixture
def live(small_settings):
    solver = shared_solver(small_settings(fluid={"depth": 0.15, "x_min": 0.0, "x_max": 0.15}))
    return solver, solver.save_state()


@pytest.mark.parametrize("switch, other", [("kernel", "cubic"), ("eos", "linear"), ("density_diffusion", "none"),
                                           ("density_diffusion", "fourtakas"), ("viscosity", "laminar"),
                                           ("turbulence", "sps"), ("turbulence", "mixing_length")])
def test_flipping_a_model_changes_the_run_and_flipping_back_restores_it(live, switch, other):
    solver, saved = live
    first = run_from(solver, saved)
    original = solver.settings[f"physics.{switch}"]
    solver.set_models(**{switch: other})
    flipped = run_from(solver, saved)
    assert np.abs(flipped - first).max() > 1e-9
    solver.set_models(**{switch: original})
    np.testing.assert_array_equal(run_from(solver, saved), first)


def test_a_runtime_number_changes_the_run_without_rebuilding(live):
    solver, saved = live
    first = run_from(solver, saved)
    solver.set_number("alpha", 0.5)
    assert np.abs(run_from(solver, saved) - first).max() > 1e-9
    solver.set_number("alpha", solver.settings["physics.alpha"])
    np.testing.assert_array_equal(run_from(solver, saved), first)


def test_unknown_model_name_is_refused(live):
    solver, _ = live
    with pytest.raises(ConfigError, match="physics.kernel"):
        solver.set_models(kernel="gaussian")
