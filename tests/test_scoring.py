"""Error figures on synthetic series with known answers, and the references they are taken against."""
import math

import numpy as np
import pytest

from tisph.config import ConfigError, load_settings
from tisph.analysis.linear_sloshing import LinearSloshing
from tisph.analysis import scoring
from tisph.analysis.scoring import Reference, ks_statistic, pareto_front, peak_error, rms_error, score

from conftest import SCENES

OMEGA = 2 * math.pi  # period 1 s
T = np.linspace(0.0, 4.0, 4001)  # four whole periods


def test_identical_series_score_zero():
    y = np.sin(OMEGA * T)
    s = score(T, y, Reference("same", T, y))
    assert s.rms == 0 and s.peak == 0 and s.ks == 0 and s.rms_rel == 0
    assert s.corr == pytest.approx(1.0)
    assert (s.t_min, s.t_max) == (0.0, 4.0)


def test_shifted_sine_has_the_closed_form_rms_and_peak():
    # sin(a) - sin(a + phi) = -2 sin(phi/2) cos(a + phi/2): RMS sqrt(2)|sin(phi/2)|, peak 2|sin(phi/2)|
    phi = 0.3
    a, b = np.sin(OMEGA * T), np.sin(OMEGA * T + phi)
    assert rms_error(a, b) == pytest.approx(math.sqrt(2) * math.sin(phi / 2), rel=1e-3)
    assert peak_error(a, b) == pytest.approx(2 * math.sin(phi / 2), rel=1e-4)
    s = score(T, a, Reference("shifted", T, b))
    assert s.rms == pytest.approx(math.sqrt(2) * math.sin(phi / 2), rel=1e-3)
    assert s.rms_rel == pytest.approx(s.rms, rel=1e-5)  # unit amplitude
    assert s.corr == pytest.approx(math.cos(phi), rel=1e-3)
    # over whole periods both take the same values: KS sees no difference (it is blind to phase)
    assert s.ks < 0.01


def test_ks_of_clearly_different_distributions():
    u = np.linspace(0.0, 1.0, 1001)
    assert ks_statistic(u, u + 2.0) == 1.0  # disjoint
    assert ks_statistic(u, u + 0.5) == pytest.approx(0.5, abs=2e-3)  # half the mass moved past the other
    assert ks_statistic(u, 2.0 * u) == pytest.approx(0.5, abs=2e-3)  # U(0,1) vs U(0,2): sup at x = 1
    assert ks_statistic([0.0], [1.0]) == 1.0
    assert ks_statistic([1.0, 2.0, 3.0], [3.0, 1.0, 2.0]) == 0.0  # order does not matter
    assert math.isnan(ks_statistic([], [1.0]))


def test_ks_matches_the_textbook_value_for_small_samples():
    # F_a, F_b step by 1/3 and 1/2; at x = 2: F_a = 2/3, F_b = 0
    assert ks_statistic([1, 2, 3], [4, 5]) == 1.0
    assert ks_statistic([1, 2, 5], [3, 4]) == pytest.approx(2 / 3)


def test_series_on_different_times_are_interpolated_onto_common_times():
    t_ref = np.linspace(0.0, 2.0, 201)
    t_run = np.linspace(0.5, 3.0, 97) + 0.003  # offset, coarser, starting later, ending later
    ref = Reference("sine", t_ref, np.sin(OMEGA * t_ref))
    s = score(t_run, np.sin(OMEGA * t_run), ref)
    assert s.t_min == pytest.approx(t_run[0]) and s.t_max == pytest.approx(2.0)
    assert s.rms < 2e-3  # only interpolation error
    w = score(t_run, np.sin(OMEGA * t_run), ref, window=(1.0, 1.5))
    assert (w.t_min, w.t_max) == (1.0, 1.5)


def test_nan_rows_are_dropped_and_no_overlap_gives_nan():
    y = np.sin(OMEGA * T)
    y_nan = y.copy()
    y_nan[::7] = np.nan
    assert score(T, y_nan, Reference("s", T, y)).rms < 1e-4
    far = Reference("later", T + 10.0, y)
    assert math.isnan(score(T, y, far).rms) and score(T, y, far).n == 0


def test_analytic_reference_is_evaluated_at_the_common_times():
    ref = Reference("f", at=lambda t: np.sin(OMEGA * t), t_min=0.0, t_max=1.0)
    s = score(T, np.sin(OMEGA * T) + 0.01, ref)
    assert s.rms == pytest.approx(0.01) and s.peak == pytest.approx(0.01) and s.t_max == 1.0


def test_pareto_front():
    cost = [1.0, 2.0, 3.0, 4.0, float("nan"), 0.5]
    err = [0.5, 0.6, 0.2, 0.1, 0.0, float("nan")]
    assert pareto_front(cost, err) == [0, 2, 3]  # 1 is beaten by 0; NaN points never count


def test_linear_reference_and_its_window_for_the_thesis_variations():
    v1 = load_settings(SCENES / "sloshing_v1.toml")
    eta = next(p for p in v1.probes if p.name == "eta")
    ref = scoring.linear_reference(v1, eta, 10.0)
    assert ref.t_max == pytest.approx(2.41, abs=0.01)  # past the validated [0, 2] s, before the beat grows
    t = np.linspace(0, 2, 11)
    assert np.allclose(ref.values(t), LinearSloshing(1.73, 0.6, 0.025, 1.3).elevation(0.05, t))
    v2 = load_settings(SCENES / "sloshing_v2.toml")
    assert scoring.linear_window(scoring.linear_model(v2), 10.0) == pytest.approx(3.01, abs=0.01)
    p_low = next(p for p in v1.probes if p.name == "p_low")
    p_ref = scoring.linear_reference(v1, p_low, 10.0).values(t)
    assert np.allclose(p_ref, LinearSloshing(1.73, 0.6, 0.025, 1.3).pressure(0.012, 0.1, t))
    assert p_ref[0] == pytest.approx(1000 * 9.81 * 0.5, rel=0.1)  # about hydrostatic, 0.5 m down
    assert "baffle" in scoring.linear_unsupported(load_settings(SCENES / "sloshing_v1_baffle.toml"))
    assert "motion.type" in scoring.linear_unsupported(load_settings(SCENES / "still_tank.toml"))


def test_csv_reference_and_its_errors(tmp_path):
    good = tmp_path / "ref.csv"
    good.write_text("t,eta,other\n0.2,2,9\n0.0,0,9\n0.1,1,x\n")
    ref = scoring.csv_reference(good, "eta")
    assert list(ref.t) == [0.0, 0.1, 0.2] and list(ref.y) == [0.0, 1.0, 2.0]  # sorted by t
    with pytest.raises(ConfigError, match=r"--column 'p': not a column of .*ref.csv; it has: t, eta, other"):
        scoring.csv_reference(good, "p")
    no_t = tmp_path / "no_t.csv"
    no_t.write_text("time,eta\n0,0\n1,1\n")
    with pytest.raises(ConfigError, match="no column 't'"):
        scoring.csv_reference(no_t, "eta")
    with pytest.raises(ConfigError, match="no such file"):
        scoring.csv_reference(tmp_path / "missing.csv", "eta")


@pytest.mark.parametrize("text", ["1", "a,b", "2,1", "-1,2", "0,inf"])
def test_bad_window(text):
    with pytest.raises(ConfigError, match="--window"):
        scoring.parse_window(text)
