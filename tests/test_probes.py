"""Probes on states with known answers: still water, a dry point, a synthetic fraction profile."""
import numpy as np
import pytest

from tisph.config import ConfigError, settings_from_dict
from tisph.probes import surface_height

from conftest import merge, shared_solver

DP = 0.01
COLUMN = {
    "tank": {"length": 0.6, "height": 0.4, "lid": False},
    "fluid": {"depth": 0.2, "x_min": 0.0, "x_max": 0.3},
    "resolution": {"dp": DP},
    "probes": [
        {"name": "eta", "type": "elevation", "x": 0.15},
        {"name": "eta_mp", "type": "elevation", "x": 0.15, "method": "max_particle"},
        {"name": "eta_dry", "type": "elevation", "x": 0.5},
        {"name": "p_mid", "type": "pressure", "x": 0.15, "z": 0.1},
        {"name": "p_dry", "type": "pressure", "x": 0.5, "z": 0.1},
    ],
}


def test_probes_at_rest_read_the_still_state():
    solver = shared_solver(settings_from_dict(COLUMN))
    eta, eta_mp, eta_dry, p_mid, p_dry = solver.measure()
    assert abs(eta) < 0.05 * DP  # the kernel fraction crosses 0.5 at the block's top face
    assert eta_mp == pytest.approx(0.0, abs=1e-12)  # top particle at 0.2 - dp/2, plus dp/2
    assert eta_dry == pytest.approx(-0.2)  # no water: the surface is the bottom
    assert p_mid == pytest.approx(1000 * 9.81 * 0.1, rel=0.01)
    assert p_dry == 0.0


def test_surface_height_interpolates_the_half_crossing():
    dz = 0.001
    z = np.arange(0, 0.1, dz)
    phi = np.clip((0.05 - z) / 0.01 + 0.5, 0, 1.0)  # falls through 0.5 at z = 0.05
    assert surface_height(phi, dz) == pytest.approx(0.05, abs=1e-12)
    phi_spray = phi.copy()
    phi_spray[80] = 0.4  # a droplet above the surface does not count
    assert surface_height(phi_spray, dz) == pytest.approx(0.05, abs=1e-12)
    assert surface_height(np.zeros_like(z), dz) == 0.0
    assert surface_height(np.ones_like(z), dz) == pytest.approx(z[-1])


def test_probe_method_is_validated():
    bad = merge(COLUMN, {"probes": [{"name": "e", "type": "elevation", "x": 0.1, "method": "highest"}]})
    with pytest.raises(ConfigError, match="method.*'fraction', 'max_particle'"):
        settings_from_dict(bad)
    bad = merge(COLUMN, {"probes": [{"name": "p", "type": "pressure", "x": 0.1, "z": 0.1, "method": "fraction"}]})
    with pytest.raises(ConfigError, match="only elevation probes"):
        settings_from_dict(bad)
