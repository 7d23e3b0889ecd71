"""The batch run: progress on terminals only, failure reported as status, motion from a file."""
import io
import json

import numpy as np

from tisph.motion import Sinusoid
from tisph.runner import Progress, run

from conftest import shared_solver


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_shows_time_rate_and_time_left_on_a_terminal_only():
    term = FakeTerminal()
    p = Progress(10.0, term, every_s=0.0)
    p.update(2.5, 100)
    p.close()
    text = term.getvalue()
    assert "t = 2.500 / 10 s" in text and "steps 100" in text and "steps/s" in text and "left" in text
    pipe = io.StringIO()
    q = Progress(10.0, pipe, every_s=0.0)
    q.update(2.5, 100)
    q.close()
    assert pipe.getvalue() == ""


def test_a_failing_run_is_reported_unstable_with_cause_step_and_time(small_settings, tmp_path):
    # a density ceiling the hydrostatic column already exceeds at the bottom: excluded at once
    s = small_settings(domain={"rho_max": 1000.5}, time={"t_end": 0.05},
                       probes=[{"name": "p", "type": "pressure", "x": 0.15, "z": 0.05}])
    summary = run(s, tmp_path, progress_stream=io.StringIO())
    assert summary["status"] == "unstable"
    assert "density outside" in summary["reason"] and "in step 1, from t = 0 s" in summary["reason"]
    assert summary["steps"] == 0 and summary["t_end"] == 0.0  # the failed step is not taken
    assert summary["particles_excluded"] > 0.01 * summary["particles_fluid"]
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "unstable"


def test_a_stable_run_with_too_low_a_sound_speed_is_warned_about(small_settings, tmp_path):
    """docs/stability.md: a low coefsound lets the density vary by tens of % without any
    particle leaving [700, 1300]; the summary says so instead of passing it as fine."""
    column = {"depth": 0.2, "x_min": 0.0, "x_max": 0.15}
    low = run(small_settings(fluid=column, physics={"coefsound": 3.0}, time={"t_end": 0.12},
                             probes=[{"name": "p", "type": "pressure", "x": 0.05, "z": 0.05}]),
              tmp_path / "low", progress_stream=io.StringIO())
    fine = run(small_settings(fluid=column, time={"t_end": 0.12},
                              probes=[{"name": "p", "type": "pressure", "x": 0.05, "z": 0.05}]),
               tmp_path / "fine", progress_stream=io.StringIO())
    assert low["status"] == "ok" and low["max_density_error"] > 0.03
    assert len(low["warnings"]) == 1 and "physics.coefsound" in low["warnings"][0]
    assert fine["max_density_error"] < 0.01 and fine["warnings"] == []


def test_motion_file_reproduces_the_sinusoid(small_settings, tmp_path):
    motion = Sinusoid(0.01, 0.4)
    t = np.linspace(0.0, 0.2, 2001)
    table = tmp_path / "motion.csv"
    np.savetxt(table, np.column_stack([t, [motion.position(x) for x in t]]), delimiter=",", header="t,x")
    results = []
    for m in ({"type": "sinusoid", "amplitude": 0.01, "period": 0.4}, {"type": "file", "file": str(table)}):
        solver = shared_solver(small_settings(motion=m))
        while solver.t < 0.1 and solver.step():
            pass
        results.append(solver.fluid_state()["v"])
    scale = np.abs(results[0]).max()
    assert scale > 1e-3
    # piecewise-linear position: velocity differs from the sinusoid by O(dt_table^2)
    assert np.abs(results[0] - results[1]).max() < 0.02 * scale


def test_a_failed_step_keeps_the_last_good_state(small_settings):
    solver = shared_solver(small_settings(domain={"rho_max": 1001.0}))
    for _ in range(3):
        solver.integrator.predictor(0.0, 0.0, 0.0)  # a no-op stage: level n saved
    before = solver.particles.by_id()
    solver.settings.values["domain.excluded_max"] = 0.0
    assert not solver.step()
    after = solver.particles.by_id()
    np.testing.assert_array_equal(after["x"], before["x"])
    np.testing.assert_array_equal(after["v"], before["v"])
    np.testing.assert_array_equal(after["rho"], before["rho"])
    failed = (after["kind"] == -1) & (before["kind"] == 0)
    # the deep ones: rho > 1001 kg/m^3 below 0.08 m of water at c0 = 28 m/s
    assert failed.any() and np.all(before["x"][failed, 1] < 0.2 - 0.08)


def test_a_particle_inside_a_wall_is_caught(small_settings):
    solver = shared_solver(small_settings())
    d = solver.particles.state.to_numpy()
    fluid = np.flatnonzero(d["kind"] == 0)
    d["x"][fluid[0]] = [-0.012, 0.1]  # behind the first layer of the left wall
    solver.particles.restore(d)
    solver.step()
    assert solver.excluded[3] == 1 and sum(solver.excluded) == 1
    assert solver.status == "ok"  # one particle is within domain.excluded_max
    d = solver.particles.state.to_numpy()
    d["x"][np.flatnonzero(d["kind"] == 0)[0]] = [0.1, 1e3]  # a second one leaves the domain
    solver.particles.restore(d)
    solver.step()
    assert solver.excluded == [1, 0, 0, 1]  # each counted once: the counters start at zero every step
