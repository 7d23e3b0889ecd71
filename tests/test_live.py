"""The live sandbox's controller, driven by a scripted sequence of changes (no display)."""
import math

import numpy as np
import pytest

from tisph.config import ConfigError, settings_from_dict
from tisph.stepping.integrators import Symplectic, Verlet
from tisph.live.controller import Controller
from tisph.live.motion import AdjustableSinusoid
from tisph.motion import Sinusoid

from conftest import SMALL_TANK, merge

SLOSH = merge(SMALL_TANK, {"motion": {"type": "sinusoid", "amplitude": 0.01, "period": 0.5},
                           "output": {"interval": 0.005}, "baffle": {"height": 0.1, "thickness": 0.02},
                           "probes": [{"name": "eta", "type": "elevation", "x": 0.05},
                                      {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}]})


@pytest.fixture(scope="module")
def live():
    return Controller(settings_from_dict(SLOSH))


def steps(c, n):
    for _ in range(n):
        assert c.single_step(), c.solver.reason


def test_adjustable_sinusoid_is_the_thesis_motion_until_changed():
    a, ref = AdjustableSinusoid(0.02, 1.3, 0.1), Sinusoid(0.02, 1.3)
    for t in np.linspace(0, 3, 17):
        assert a.position(t) == pytest.approx(ref.position(t), abs=1e-15)
        assert a.velocity(t) == pytest.approx(ref.velocity(t), abs=1e-14)


def test_adjustable_sinusoid_never_jumps():
    m = AdjustableSinusoid(0.02, 1.3, 0.1)
    for t, change in ((0.4, lambda t: m.set_period(t, 0.9)), (1.1, lambda t: m.set_amplitude(t, 0.05))):
        before = m.position(t)
        change(t)
        assert m.position(t) == pytest.approx(before, abs=1e-15)
        dt = 1e-7  # the velocity is the derivative of the position
        assert (m.position(t + dt) - m.position(t)) / dt == pytest.approx(m.velocity(t + dt / 2), rel=1e-4)
    assert m.amplitude(1.1 + 0.9) == pytest.approx(0.05)  # the ramp lasts one (new) period
    assert m.period == pytest.approx(0.9)
    with pytest.raises(ValueError, match="sized for"):
        m.set_amplitude(2.0, 0.2)


def test_every_switch_takes_effect_and_compiles_once(live):
    c = live
    c.reset()
    flips = [("kernel", "cubic"), ("eos", "linear"), ("viscosity", "laminar"), ("turbulence", "sps"),
             ("density_diffusion", "fourtakas"), ("integrator", "verlet")]
    for switch, value in flips:
        c.set_model(switch, value)
        assert c.models()[switch] == value
        steps(c, 5)
    assert isinstance(c.solver.integrator, Verlet) and c.solver.models.turbulence != 0
    assert c.solver.status == "ok"
    for switch, value in reversed(flips):  # flipping back: every combination is already compiled
        original = SLOSH.get("physics", {}).get(switch)
        back = {"kernel": "wendland", "eos": "tait", "viscosity": "artificial", "turbulence": "none",
                "density_diffusion": "molteni", "integrator": "symplectic"}[switch]
        assert original in (None, back)
        assert c.set_model(switch, back) is False
        assert "compiling" not in c.message
    assert isinstance(c.solver.integrator, Symplectic)
    steps(c, 5)
    assert c.solver.status == "ok"


def test_a_first_flip_says_it_compiles():
    fresh = Controller(settings_from_dict(SLOSH))
    assert fresh.set_model("eos", "linear") is True and "compiling" in fresh.message
    assert fresh.set_model("eos", "tait") is False


def test_numbers_change_without_a_new_model_combination(live):
    c = live
    c.reset()
    models = c.solver.models
    c.set_number("alpha", 0.3)
    assert c.solver.prm.get("alpha") == pytest.approx(0.3)
    c.set_number("coefsound", 10.0)
    assert c.solver.prm.get("c0") == pytest.approx(10.0 * math.sqrt(9.81 * 0.2))
    c.solver.measure()
    dt_a = c.solver.cfl_time_step()
    c.set_number("cfl", 0.1)
    steps(c, 1)
    assert c.solver.dt == pytest.approx(dt_a * 0.1 / 0.2, rel=1e-6)  # forces of that state: same limits
    assert c.solver.models is models  # nothing to compile
    c.set_number("alpha", 0.02)
    c.set_number("coefsound", 20.0)
    c.set_number("cfl", 0.2)


def test_amplitude_and_period_sliders_move_the_tank_smoothly(live):
    c = live
    c.reset()
    steps(c, 30)
    assert c.reference(c.series_t) is not None
    x_before = c.solver.tank_x()
    c.set_number("amplitude", 0.02)
    c.set_number("period", 0.4)
    assert c.solver.tank_x() == pytest.approx(x_before, abs=1e-15)
    assert c.reference(c.series_t) is None  # the linear reference no longer applies
    steps(c, 30)
    assert c.solver.status == "ok"
    with pytest.raises(ConfigError, match="amplitude"):
        c.set_number("amplitude", 1.0)  # beyond what the grid was sized for
    c.reset()  # back to the start: the tank ramps from the built amplitude to the new one
    assert c.solver.t == 0.0 and c.solver.tank_x() == pytest.approx(0.01)
    c.set_number("amplitude", 0.01)
    c.set_number("period", 0.5)
    c.reset()
    assert c.reference([0.0, 0.1]) is not None


def test_pause_single_step_and_reset(live):
    c = live
    c.reset()
    start = c.solver.fluid_state()["x"].copy()
    c.paused = False
    c.toggle_pause()
    assert c.advance(0.05) == 0 and c.solver.steps == 0
    c.single_step()
    assert c.solver.steps == 1
    c.toggle_pause()
    n = c.advance(0.2)
    assert n >= 1 and c.solver.steps == 1 + n
    st = c.stats()
    assert st.particle_steps_per_s > 0 and st.sim_per_wall > 0 and st.particles == c.solver.n_particles
    assert len(c.series_t) == len(c.series_eta) >= 1
    c.reset()
    assert c.solver.t == 0.0 and c.solver.steps == 0
    np.testing.assert_array_equal(c.solver.fluid_state()["x"], start)


def test_geometry_changes_rebuild_the_particles():
    c = Controller(settings_from_dict(SLOSH))
    c.set_model("viscosity", "laminar")
    c.set_number("alpha", 0.05)
    n = c.solver.n_particles
    c.rebuild(dp=0.02)
    assert c.solver.n_particles < n / 2 and "rebuilding" in c.message
    assert c.models()["viscosity"] == "laminar" and c.numbers()["alpha"] == 0.05  # kept
    c.rebuild(baffle=True)
    assert (c.solver.snapshot_fields()["kind"] == 2).any()
    c.rebuild(depth=0.15)
    assert c.solver.initial.still_level == pytest.approx(0.15, abs=0.01)
    steps(c, 3)


def test_the_scheme_switch_rebuilds_and_the_tolerances_reach_the_solver():
    from tisph.dfsph.solver import DfsphSolver
    from tisph.solver import Solver

    c = Controller(settings_from_dict(SLOSH))
    assert not c.solver.launches_span_sorts()  # WCSPH's launch ends at a sort: the window takes turns
    c.set_number("alpha", 0.05)
    c.rebuild(scheme="dfsph")
    assert isinstance(c.solver, DfsphSolver) and c.numbers()["alpha"] == 0.05  # the numbers kept
    assert c.solver.launches_span_sorts()  # one thread, one launch: the window steps beside show()
    from tisph.schemes import new_solver
    assert not new_solver(c.solver.settings, parallel=True).launches_span_sorts()  # threads: a launch a pass
    shown = c.scheme_numbers()  # the window's sliders: the scheme's own
    assert "density_tolerance" in shown and "alpha" in shown and "cfl" not in shown and "coefsound" not in shown
    c.set_number("density_tolerance", 1e-9)  # read by the next solve: too tight for its cap
    c.solver.settings.values = {**c.solver.settings.values, "dfsph.max_iterations": 2}
    while c.solver.step():
        assert c.solver.t < 0.5
    assert "density solve did not converge" in c.solver.reason
    c.rebuild(scheme="wcsph")
    assert isinstance(c.solver, Solver) and c.solver.status == "ok"
    assert "cfl" in c.scheme_numbers() and "divergence_tolerance" not in c.scheme_numbers()


@pytest.mark.parametrize("call, words", [
    (lambda c: c.set_model("kernal", "cubic"), ["unknown switch", "kernel"]),
    (lambda c: c.set_model("kernel", "gauss"), ["physics.kernel", "'cubic'"]),
    (lambda c: c.set_number("alfa", 0.1), ["unknown number", "alpha"]),
    (lambda c: c.set_number("alpha", -1.0), ["physics.alpha", "-1"]),
    (lambda c: c.rebuild(width=1.0), ["not a geometry setting", "dp"]),
    (lambda c: c.rebuild(scheme="isph"), ["time.scheme", "'dfsph'"]),
])
def test_bad_changes_are_refused_with_the_allowed_values(live, call, words):
    with pytest.raises(ConfigError) as e:
        call(live)
    for w in words:
        assert w in str(e.value)


# -- the window's sliders and layout (no display: constants and text only) -----------------

def test_every_slider_range_lies_in_its_parameter_range(live):
    from tisph.config import PARAM_BY_KEY
    from tisph.live import window
    from tisph.live.controller import GEOMETRY, NUMBERS

    assert set(window.SLIDER_KEYS) == set(NUMBERS) | {"dp", "depth"}  # every number and geometry slider
    caps = window.slider_caps(live)
    assert caps == {"amplitude": pytest.approx(4 * 0.01), "depth": pytest.approx(0.9 * live.settings["tank.height"])}
    for name, key in window.SLIDER_KEYS.items():
        assert key == {**NUMBERS, **GEOMETRY}[name]
        p = PARAM_BY_KEY[key]
        lo, hi = window.slider_range(name, caps.get(name))
        assert lo < hi
        for v in (lo, hi):  # inside the table's range, open ends included
            assert p.low is None or v > p.low or (v == p.low and not p.low_open), (name, v, p.allowed())
            assert p.high is None or v < p.high or (v == p.high and not p.high_open), (name, v, p.allowed())
        if p.high is not None and window.UI_BOUNDS[name][1] is None:
            assert hi == p.high  # a closed range is the table's own
        if name in window.STATIC_RANGES:
            assert window.STATIC_RANGES[name] == (lo, hi)
    assert window.slider_range("cfl") == (0.05, PARAM_BY_KEY["time.cfl"].high)


def test_a_slider_bound_outside_the_table_is_clamped_and_a_missing_one_refused(monkeypatch):
    from tisph.live import window

    monkeypatch.setitem(window.UI_BOUNDS, "cfl", (0.05, 2.0))
    assert window.slider_range("cfl") == (0.05, 1.0)  # time.cfl is (0, 1]
    monkeypatch.setitem(window.UI_BOUNDS, "cfl", (None, 0.5))
    with pytest.raises(ConfigError, match="time.cfl"):
        window.slider_range("cfl")  # the table's low 0 is open: the slider needs a UI low above it
    monkeypatch.setitem(window.UI_BOUNDS, "alpha", (None, None))
    with pytest.raises(ValueError, match="physics.alpha"):
        window.slider_range("alpha")  # [0, inf): no maximum to slide to


def test_an_untouched_slider_keeps_the_exact_value():
    """GGUI's sliders are f32: 1.3 comes back as 1.2999999523, which must not count as a change."""
    from tisph.live.window import LiveWindow

    class Widgets:
        moved = None

        def slider_float(self, label, value, lo, hi):
            return float(np.float32(value if self.moved is None else self.moved))

    w = Widgets()
    for value in (1.3, 0.025, 0.01, 20.0):
        assert LiveWindow._slider(None, w, "x", value, 0.0, 40.0) == value
    w.moved = 0.1
    assert LiveWindow._slider(None, w, "x", 1.3, 0.0, 40.0) == 0.1


def test_a_frame_steps_for_what_the_drawing_leaves_and_at_least_as_long_as_it_draws():
    """At 20 frames/s: a 7 ms drawing leaves 43 ms of stepping; a 54 ms one (software Vulkan's
    show()) would leave none, and the frame steps 54 ms instead; after a 3 s rebuild, four
    frame times; never under 2 ms."""
    from tisph.live.pacing import stepping_budget

    assert stepping_budget(0.05, 0.007) == pytest.approx(0.043)
    assert stepping_budget(0.05, 0.054) == pytest.approx(0.054)
    assert stepping_budget(0.05, 3.0) == pytest.approx(0.2)
    assert stepping_budget(0.05, 0.0) == pytest.approx(0.05)
    assert stepping_budget(0.001, 0.0005) == pytest.approx(0.002)


def test_overlapped_a_frame_steps_beside_show_and_at_least_as_long_as_it_renders():
    """At 20 frames/s: 5 ms of widgets and drawing calls leave 45 ms of stepping beside show();
    a 60 ms show() makes it 60 ms; after a 3 s rebuild the steps last the 20 ms show(), a 3 s
    show() four frame times; never under 2 ms."""
    from tisph.live.pacing import overlapped_budget

    assert overlapped_budget(0.05, 0.005, 0.02) == pytest.approx(0.045)
    assert overlapped_budget(0.05, 0.005, 0.06) == pytest.approx(0.06)
    assert overlapped_budget(0.05, 3.0, 0.02) == pytest.approx(0.02)
    assert overlapped_budget(0.05, 0.0, 3.0) == pytest.approx(0.2)
    assert overlapped_budget(0.001, 0.0005, 0.0) == pytest.approx(0.002)


def test_the_stepping_thread_steps_one_advance_at_a_time_and_hands_back_its_failure():
    import threading
    import time

    from tisph.live.pacing import SteppingThread

    class Fake:
        def __init__(self, fail=False):
            self.calls, self.fail = [], fail

        def advance(self, budget_s, lead_s=0.0):
            start = time.perf_counter()
            time.sleep(0.02)
            self.calls.append((budget_s, lead_s, threading.get_ident(), start, time.perf_counter()))
            if self.fail:
                raise RuntimeError("unstable")

    stepping, c = SteppingThread(), Fake()
    stepping.start(c, 0.04, lead_s=0.01)
    stepping.start(c, 0.05, lead_s=0.02)  # waits for the first
    stepping.join()
    (b1, l1, id1, _, end1), (b2, l2, id2, start2, _) = c.calls
    assert (b1, l1, b2, l2) == (0.04, 0.01, 0.05, 0.02)
    assert threading.get_ident() not in (id1, id2)  # not the caller's thread
    assert start2 >= end1  # never two advances at once
    stepping.start(Fake(fail=True), 0.04, lead_s=0.0)
    with pytest.raises(RuntimeError, match="unstable"):
        stepping.join()
    stepping.join()  # raised once


def test_a_lead_carries_the_first_run_past_the_plot_samples(live, monkeypatch):
    """Beside show() only a launch under way runs (`tisph.live.pacing`): with `lead_s` the first
    run's stop is `lead_s` at the pace of a run past the time, not the plot's next sample;
    the later runs stop at the samples again; the pace of a run is the fastest one's."""
    c = live
    c.reset()
    c.advance(0.05)
    assert c.launch_pace >= c.stats().sim_per_wall > 0.0  # the fastest run, at least the mean
    stops, real = [], c.solver.advance

    def recorded(t_stop=math.inf, max_steps=64):
        stops.append((c.solver.t, t_stop))
        return real(t_stop, max_steps)

    monkeypatch.setattr(c.solver, "advance", recorded)
    interval = c.settings["output.interval"]
    c.advance(0.0)
    (t, stop), = stops
    assert t < stop <= t + interval  # the next sample
    stops.clear()
    c.launch_pace = 0.5
    c.advance(0.1, lead_s=0.08)
    (t, stop), later = stops[0], stops[1:]
    assert stop == pytest.approx(t + 0.04)
    assert later and all(t < stop <= t + interval for t, stop in later)
    assert c.launch_pace >= 0.9 * 0.5  # forgotten by a tenth an advance at most


def test_the_side_panel_fits_the_default_window():
    """From ImGui's metrics (7-px characters, 23-px widget rows, 17-px text lines), the panel's
    widest line ends inside the window and its sub-windows stack within the window's height."""
    from tisph.live import window as lw
    from tisph.live.controller import GEOMETRY, NUMBERS, SWITCHES, Stats

    W, H = lw.SIZE
    assert (W, H) == (1280, 784)
    left, right = lw.PANEL_X * W, (lw.PANEL_X + lw.PANEL_W) * W
    assert right <= W and lw.TANK_AREA[2] <= lw.PANEL_X and lw.PLOT_AREA[2] <= lw.PANEL_X
    text_left = left + lw.BORDER_PX + lw.PAD_PX
    text_right = right - lw.BORDER_PX - lw.PAD_PX

    def ends(line):
        return text_left + len(line) * lw.CHAR_PX

    worst = Stats(12345.678, 123456789, 12345678, 123.45e6, 1234.567, "ok", "")
    long_message = ("live: fluid.depth = 1.035: must be below tank.height = 1.15, and the tank must "
                    "hold the walls of 3 layers too; choose a smaller depth")
    for colour in ("velocity", "vorticity", "pressure"):
        for linear in (True, False):
            for message in ("", "alpha = 0.1", long_message):
                lines = lw.run_text(worst, colour, 123456.7, "a_long_probe_name", 0.0123456, linear, message)
                assert len(lines) <= lw.RUN_LINES
                for line in lines:
                    assert ends(line) <= text_right, line
    legend = lw.run_text(worst, "velocity", 1.0, "eta", 0.03, True, "")[3:]
    assert any("blue" in s for s in legend) and any("grey linear" in s for s in legend)
    assert any("dark zero" in s for s in legend)
    # the old legend, 57 characters at 0.71 of the width, ran out of the window ("grey lin")
    assert 0.71 * W + lw.BORDER_PX + lw.PAD_PX + 57 * lw.CHAR_PX > W
    # widget labels and titles
    for label in [f"{s}: {c}" for s in SWITCHES for c in ("density_diffusion", "mixing_length")] + \
            ["Geometry (rebuilds the particles)", "Numbers (no recompile)"]:
        assert ends(label) <= text_right, label

    def height(rows, lines=0):  # title bar, padding above and below, rows, no spacing after the last
        return 19 + 2 * 8 + rows * 23 + lines * 17 - 4

    need = [height(len(SWITCHES)), height(len(NUMBERS) - 2), height(len(GEOMETRY) + 1), height(5, lw.RUN_LINES)]
    boxes = list(lw.LiveWindow._panels(None))
    assert [b[0] for b in boxes] == ["Models", "Numbers (no recompile)", "Geometry (rebuilds the particles)", "Run"]
    for (title, x, y, w, h), px in zip(boxes, need):
        assert (x, w) == (lw.PANEL_X, lw.PANEL_W)
        assert h * H >= px, title  # no scroll bar
    assert boxes[0][2] == 0.0 and all(a[2] + a[4] == pytest.approx(b[2]) for a, b in zip(boxes, boxes[1:]))
    assert (boxes[-1][2] + boxes[-1][4]) * H <= H


def test_the_plot_lines_are_told_apart():
    from tisph.live import window as lw

    def apart(a, b):
        return max(abs(x - y) for x, y in zip(a, b))

    assert apart(lw.AXIS_COLOUR, lw.LINEAR_COLOUR) >= 0.3  # the zero line is not the linear theory's grey
    assert apart(lw.AXIS_COLOUR, lw.SPH_COLOUR) >= 0.3 and apart(lw.LINEAR_COLOUR, lw.SPH_COLOUR) >= 0.3
    assert max(lw.AXIS_COLOUR) < min(lw.LINEAR_COLOUR)  # darker
    assert 1.0 / lw.SIZE[1] < lw.AXIS_WIDTH < lw.SPH_WIDTH < lw.LINEAR_WIDTH  # thin, yet at least a pixel
