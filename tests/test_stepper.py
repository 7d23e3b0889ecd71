"""Several steps a launch (`Solver.advance`, `tisph.stepper`) give the run of one step at a time.

The launch does in its workers what `Solver.step` does in Python between kernels: the
time step, the tank's position, the cells' drift bound, the exclusions.  So every
difference from `step()` would be a bug in that transcription, and the runs are compared
to round-off, failures included.
"""
import numpy as np
import pytest

from tisph.stepping import stepper

from conftest import shared_solver, stepped

STEPS = 150
COLUMN = {"depth": 0.2, "x_min": 0.0, "x_max": 0.15}


@pytest.fixture
def shaken(small_settings):
    base = {"motion": {"type": "sinusoid", "amplitude": 0.02, "period": 0.3},
            "probes": [{"name": "eta", "type": "elevation", "x": 0.05},
                       {"name": "p", "type": "pressure", "x": 0.02, "z": 0.05}]}
    return lambda **extra: small_settings(**{**base, **extra})


@pytest.fixture
def launches(monkeypatch):
    """The (reason, steps) of every launch of the stepper."""
    from conftest import recorded_calls

    return recorded_calls(monkeypatch, stepper.Stepper, "run", lambda out: out[:2])


def record(solver):
    """What two runs are compared on (the solvers are shared, so their state is copied)."""
    return {"book": (solver.status, solver.reason, solver.steps, solver.sorts, solver.dt_floor_steps,
                     tuple(solver.excluded)), "t": solver.t, "dt": solver.dt, "dt_min": solver.dt_min,
            "h": solver.settings.h, "fluid": solver.fluid_state()}


def both_runs(settings, n, **options):
    """The records of n steps taken by step() and by advance() on the same settings."""
    return [record(stepped(shared_solver(settings, **options), n, advance)) for advance in (False, True)]


def assert_same_run(a, b):
    assert a["book"] == b["book"]
    assert a["t"] == pytest.approx(b["t"], rel=1e-14) and a["dt"] == pytest.approx(b["dt"], rel=1e-12)
    fa, fb = a["fluid"], b["fluid"]
    np.testing.assert_array_equal(fa["kind"], fb["kind"])
    np.testing.assert_allclose(fa["x"], fb["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fa["v"], fb["v"], rtol=0, atol=1e-10 * np.abs(fb["v"]).max())
    np.testing.assert_allclose(fa["rho"], fb["rho"], rtol=1e-12)


@pytest.mark.parametrize("options", [{}, {"parallel": True}], ids=["one-thread", "threads"])
def test_advance_gives_the_run_of_step_by_step(shaken, launches, options):
    """150 steps in a shaken tank, with sorts and hand-overs to `step` on the way: the same
    steps, sorts and time, the same particles and probes to round-off."""
    runs, probes = [], []
    for advance in (False, True):
        solver = stepped(shared_solver(shaken(), **options), STEPS, advance)
        runs.append(record(solver))
        probes.append(solver.measure())
    assert_same_run(*runs)
    np.testing.assert_allclose(probes[1], probes[0], rtol=1e-9, atol=1e-12)
    assert np.abs(runs[0]["fluid"]["v"]).max() > 0.05  # the shaking has set the water moving
    reasons = {why for why, _ in launches}
    # a sort falls due at the start of a step and in the middle of one: both hand over to `step`
    assert {stepper.SORT_DUE, stepper.SORT_DUE_MID_STEP} <= reasons
    assert sum(n for _, n in launches) > 0.8 * STEPS and len(launches) < STEPS / 3  # several steps a launch


def test_a_launch_holds_at_most_its_share_of_particle_steps(shaken, launches, monkeypatch):
    """A launch ends after PARTICLE_STEPS_PER_LAUNCH / n steps (a run notices a signal and shows
    its progress within about a second); cut short so, the run is the same."""
    solver = shared_solver(shaken())
    monkeypatch.setattr(stepper, "PARTICLE_STEPS_PER_LAUNCH", 3 * solver.n_particles)
    fused = record(stepped(solver, 60, advance=True))
    assert_same_run(fused, record(stepped(shared_solver(shaken()), 60, advance=False)))
    assert max(n for _, n in launches) == 3


def test_advance_stops_at_the_first_step_past_t_stop(shaken):
    solver = shared_solver(shaken())
    stepped(solver, 20, advance=False)  # a neighbour list to run on
    t0 = solver.t
    t_stop = t0 + 7.5 * solver.dt
    assert solver.advance(t_stop)
    assert solver.t >= t_stop > solver.t - solver.dt
    assert solver.steps > 20 + 1  # more than the one step `step` would take


@pytest.mark.parametrize("change", [
    {"time": {"cfl": 1.0}},  # particles excluded until too many are
    {"physics": {"coefsound": 3.0}},  # Mach ~ 0.6: densities leave [rho_min, rho_max]
], ids=["cfl-1.0", "coefsound-3"])
def test_advance_fails_where_step_by_step_fails(small_settings, change):
    """Known failure modes (tests/test_stability.py): the same reason in the same step, and the
    same last good state, kept by both."""
    runs = both_runs(small_settings(fluid=COLUMN, **change), 10 ** 5)
    assert runs[0]["book"][0] == "unstable"
    assert_same_run(*runs)


@pytest.mark.parametrize("allowed", [0.5, 0.0], ids=["run-goes-on", "run-fails"])
def test_particles_excluded_within_a_launch_are_handled_as_step_handles_them(shaken, launches, allowed):
    """rho_max lowered below the densest particles, within a launch: its corrector excludes
    them and hands over to Python, which goes on (or fails the run) as after `step`."""
    runs = []
    for advance in (False, True):
        solver = stepped(shared_solver(shaken(domain={"excluded_max": allowed})), 20, advance=False)
        rho = solver.fluid_state()["rho"]
        solver.prm.set(rho_max=float(np.sort(rho)[-5]))
        runs.append(record(stepped(solver, 30, advance)))
    assert_same_run(*runs)
    status, excluded = runs[0]["book"][0], runs[0]["book"][5]
    assert 0 < sum(excluded) and (status == "ok") is (allowed > 0)
    assert stepper.EXCLUDED_PARTICLES in {why for why, _ in launches}


def test_advance_keeps_the_laminar_and_floor_limits_of_the_time_step(shaken):
    """With laminar viscosity large enough that its diffusion limit h^2 / (8 nu) sets dt, and a
    floor coefdtmin above the CFL time step, both as `step` applies them."""
    for change, check in (({"physics": {"viscosity": "laminar", "nu": 0.5}}, "viscous"),
                          ({"time": {"coefdtmin": 0.4}}, "floor")):
        runs = both_runs(shaken(**change), 60)
        assert_same_run(*runs)
        s = runs[1]
        if check == "viscous":
            assert s["dt"] == pytest.approx(0.125 * s["h"] ** 2 / 0.5, rel=1e-12)
        else:
            assert s["book"][4] > 30 and s["dt"] == pytest.approx(s["dt_min"], rel=1e-12)


@pytest.mark.parametrize("model", ["sps", "mixing_length"])
def test_advance_gives_the_run_of_step_by_step_with_a_turbulence_model(shaken, launches, model):
    """A turbulence model adds a stress stage before each force stage of the launch: the same
    run as `step`'s, whose listed pass has the same stress loop.  C_s = 0.6 (five times the
    default) makes the stress large enough that a stale or missing one would show."""
    runs = both_runs(shaken(physics={"viscosity": "laminar", "nu": 1e-4, "turbulence": model, "cs": 0.6}),
                     STEPS, parallel=True)
    assert_same_run(*runs)
    assert sum(n for _, n in launches) > 0.8 * STEPS and len(launches) < STEPS / 3
    without = both_runs(shaken(physics={"viscosity": "laminar", "nu": 1e-4}), STEPS, parallel=True)[1]
    moved = np.abs(runs[1]["fluid"]["x"] - without["fluid"]["x"]).max()
    assert moved > 1e-6  # m: the model changes the run by far more than the 1e-12 compared to


@pytest.mark.parametrize("case", ["gather-pass", "verlet", "motion-file"])
def test_what_the_launch_does_not_cover_is_stepped_one_by_one(shaken, launches, tmp_path, case):
    """The gather pass (the GPUs' path), Verlet and a tabulated motion are left to `step`:
    `advance` then takes exactly its steps, and never launches the stepper."""
    options, extra = {}, {}
    if case == "gather-pass":
        options = {"symmetric": False}
    elif case == "verlet":
        extra = {"time": {"integrator": "verlet"}}
    else:
        table = tmp_path / "motion.csv"
        t = np.linspace(0.0, 1.0, 101)
        table.write_text("".join(f"{a:.6f}, {0.02 * np.cos(2 * np.pi * a / 0.3):.8f}\n" for a in t))
        extra = {"motion": {"type": "file", "file": str(table)}}
    assert_same_run(*both_runs(shaken(**extra), 30, **options))
    assert launches == []


def test_the_live_windows_motion_is_launched_too(shaken, launches):
    """The live window's adjustable sinusoid, its period changed on the way: `advance` launches
    it and gives the run of `step` (to round-off: the kernel may fuse A cos(omega t + phase)'s
    multiply-add); during an amplitude ramp, and before one, it steps one by one."""
    from tisph.live.motion import AdjustableSinusoid
    from tisph.solver import Solver

    records = []
    for advance in (False, True):
        motion = AdjustableSinusoid(0.02, 0.3, 0.04)
        solver = Solver(shaken(), motion=motion)
        stepped(solver, 20, advance=False)
        motion.set_period(solver.t, 0.25)
        records.append(record(stepped(solver, 60, advance)))
    assert_same_run(*records)
    assert sum(n for _, n in launches) > 30
    launches.clear()
    motion.set_amplitude(solver.t, 0.03)  # a ramp over one period from now
    assert motion.launch_form(solver.t) is None
    steps = solver.steps
    stepped(solver, 10, advance=True)
    assert launches == [] and solver.steps == steps + 10
