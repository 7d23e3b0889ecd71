"""The live sandbox's controller: owns a solver and applies the user's changes to it.

The window (`tisph.live.window`) is a thin layer that turns widgets into calls of
this class; the tests drive the same calls with no display.  Three kinds of
change, with three costs:

- a model switch (kernel, eos, viscosity, turbulence, density_diffusion,
  integrator): a compile-time argument of the kernels, so the first use of a
  combination compiles once (`compiling` says so) and every later one is cached;
- a number (alpha, nu, delta, cs, cfl, coefsound, amplitude, period, and DFSPH's two
  tolerances): a 0-D field or a Python value read each step, never a recompile;
- the geometry (baffle, dp, water depth) and the pressure scheme (wcsph, dfsph): a new
  solver (`rebuild`), which keeps the current models and numbers.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from ..config import PARAM_BY_KEY, ConfigError, Settings, settings_from_dict
from ..models import Models
from ..analysis.linear_sloshing import LinearSloshing
from ..schemes import new_solver
from ..stepping.stepper import STEPS_PER_LAUNCH
from .motion import AdjustableSinusoid

SWITCHES = ("kernel", "eos", "viscosity", "turbulence", "density_diffusion", "integrator")
NUMBERS = {  # name: settings key
    "alpha": "physics.alpha", "nu": "physics.nu", "delta": "physics.delta", "cs": "physics.cs",
    "cfl": "time.cfl", "coefsound": "physics.coefsound",
    "amplitude": "motion.amplitude", "period": "motion.period",
    "density_tolerance": "dfsph.density_tolerance", "divergence_tolerance": "dfsph.divergence_tolerance",
}
# the numbers that apply to one scheme only; the window shows a scheme's own
SCHEME_NUMBERS = {"wcsph": ("cfl", "coefsound"), "dfsph": ("density_tolerance", "divergence_tolerance")}
# the pressure scheme rebuilds too: its solver holds other fields
GEOMETRY = {"baffle": "baffle.enabled", "dp": "resolution.dp", "depth": "fluid.depth", "scheme": "time.scheme"}
COLOURS = ("velocity", "vorticity", "pressure")
MAX_AMPLITUDE_FACTOR = 4.0  # the grid is sized for amplitudes up to this times the scene's
SERIES_POINTS = 4000  # probe samples kept for the live plot
LAUNCH_PACE_KEPT = 0.9  # `Controller.launch_pace` keeps this much of itself from one advance to the next


def _key(switch: str) -> str:
    return "time.integrator" if switch == "integrator" else f"physics.{switch}"


@dataclass
class Stats:
    t: float
    steps: int
    particles: int
    particle_steps_per_s: float
    sim_per_wall: float  # simulated seconds per wall-clock second over the last advance
    status: str
    reason: str


class Controller:
    """A running scene and everything the live window can change about it."""

    def __init__(self, settings: Settings, arch: str = "cpu", precision: str = "f64"):
        self.arch, self.precision = arch, precision
        self.scene = settings
        self.paused = False
        self.colour = "velocity"
        self.message = ""  # what the window shows about the last change
        self._compiled: set[Models] = set()
        self._build(settings)

    # -- building -----------------------------------------------------------
    def _build(self, settings: Settings) -> None:
        self.settings = settings
        motion = None
        if settings["motion.type"] == "sinusoid":
            a = settings["motion.amplitude"]
            motion = AdjustableSinusoid(a, settings["motion.period"], MAX_AMPLITUDE_FACTOR * max(a, 0.005))
        self.motion = motion
        self._built_motion = (settings["motion.amplitude"], settings["motion.period"])
        self.solver = new_solver(settings, self.arch, self.precision, motion=motion)
        self._start = self.solver.save_state()
        self._compiled.add(self.solver.models)
        self.series_t: list[float] = []
        self.series_eta: list[float] = []
        self._reference_valid = motion is not None
        self._last = Stats(0.0, 0, self.solver.n_particles, 0.0, 0.0, "ok", "")
        self.launch_pace = 0.0  # simulated s per wall s of a run of steps (`advance`)
        self._sample()

    def rebuild(self, **changes) -> None:
        """Change the geometry (baffle=True, dp=0.01, depth=0.5) or the scheme (scheme="dfsph"):
        a new solver from t = 0.

        The current models and numbers are kept; everything else starts again.
        """
        values = dict(self.settings.values)
        for name, value in changes.items():
            if name not in GEOMETRY:
                raise ConfigError(f"live: {name!r} is not a geometry setting; one of {', '.join(GEOMETRY)}")
            values[GEOMETRY[name]] = value
        if self.motion is not None:
            values["motion.amplitude"] = self.motion.a_to
            values["motion.period"] = self.motion.period
        data = _as_sections(values)
        if self.settings.probes:
            data["probes"] = [{k: v for k, v in p.__dict__.items() if k != "method" or p.type == "elevation"}
                              for p in self.settings.probes]
        settings = settings_from_dict(data, where="live: ")
        settings.source, settings.base_dir, settings.text = self.settings.source, self.settings.base_dir, ""
        self.message = f"rebuilding the particles ({', '.join(f'{k} = {v}' for k, v in changes.items())})"
        self._build(settings)

    def reset(self) -> None:
        """Back to t = 0 with the current models and numbers."""
        self.solver.load_state(self._start)
        if self.motion is not None:
            # The kept state has the tank at S(0) of the amplitude it was built with: start
            # from there, and ramp to the current amplitude over the first period.
            m, built = self.motion, self._built_motion
            self.motion = self.solver.motion = AdjustableSinusoid(built[0], m.period, m.max_amplitude)
            if m.a_to != built[0]:
                self.motion.set_amplitude(0.0, m.a_to)
            self._reference_valid = (m.a_to, m.period) == built
        self.series_t.clear()
        self.series_eta.clear()
        self.message = "reset to t = 0"
        self._sample()

    # -- changes ------------------------------------------------------------
    def set_model(self, switch: str, value: str) -> bool:
        """Flip a model switch; returns True when this combination compiles now (first use)."""
        if switch not in SWITCHES:
            raise ConfigError(f"live: unknown switch {switch!r}; one of {', '.join(SWITCHES)}")
        value = PARAM_BY_KEY[_key(switch)].check(value, "live: ")
        if switch == "integrator":
            self.solver.set_integrator(value)
        else:
            self.solver.set_models(**{switch: value})
        new = self.solver.models not in self._compiled
        self._compiled.add(self.solver.models)
        self.message = f"{switch} = {value}" + (": compiling (once)" if new else "")
        return new

    def set_number(self, name: str, value: float) -> None:
        """Change a number; nothing recompiles."""
        if name not in NUMBERS:
            raise ConfigError(f"live: unknown number {name!r}; one of {', '.join(NUMBERS)}")
        key = NUMBERS[name]
        value = PARAM_BY_KEY[key].check(value, "live: ")
        s, solver = self.settings, self.solver
        if name in ("amplitude", "period"):
            if self.motion is None:
                raise ConfigError("live: this scene's tank does not move (motion.type is not 'sinusoid')")
            if name == "amplitude":
                try:
                    self.motion.set_amplitude(solver.t, value)
                except ValueError as e:
                    raise ConfigError(f"live: amplitude = {value:g}: {e}") from None
            else:
                self.motion.set_period(solver.t, value)
            self._reference_valid = False  # the linear reference is for one fixed sinusoid from rest
        s.values = {**s.values, key: value}
        if name == "coefsound":
            solver.set_number("c0", s.c0)
            solver.dt_min = s["time.coefdtmin"] * s.h / s.c0
        elif name in ("alpha", "nu", "delta", "cs"):
            solver.set_number(name, value)
        self.message = f"{name} = {value:g}"

    # -- running ------------------------------------------------------------
    def toggle_pause(self) -> None:
        self.paused = not self.paused

    def single_step(self) -> bool:
        """One step, paused or not."""
        ok = self.solver.step()
        self._sample()
        return ok

    def advance(self, budget_s: float, max_steps: int = 100000, lead_s: float = 0.0) -> int:
        """Step while the wall-clock budget lasts (the frame's share); returns the steps taken.

        The steps go through `Solver.advance`, several in one launch where it can, each run
        stopping at the next sample of the plot.  With `lead_s`, the first run goes on past
        the samples for about that many wall seconds at the pace of a run (`launch_pace`):
        the window steps in a thread while GGUI's `show()` holds Python's lock, and only a
        launch under way goes on meanwhile (`tisph.live.pacing`)."""
        if self.paused or self.solver.status != "ok":
            return 0
        solver = self.solver
        t0, sim0, n = time.perf_counter(), solver.t, 0
        lead, fastest = lead_s * self.launch_pace, 0.0
        while n < max_steps:
            before, t_before, wall_before = solver.steps, solver.t, time.perf_counter()
            t_stop = max(self._next_sample_t(), solver.t + lead)
            lead = 0.0
            ok = solver.advance(t_stop, max_steps=min(max_steps - n, STEPS_PER_LAUNCH))
            fastest = max(fastest, (solver.t - t_before) / max(time.perf_counter() - wall_before, 1e-9))
            n += solver.steps - before
            if not ok:
                self.paused = True
                self.message = f"unstable: {solver.reason} (reset or change the models)"
                break
            self._sample()
            if time.perf_counter() - t0 >= budget_s:
                break
        # the fastest run of the advance (one that did not wait on Python's lock), the last
        # one's forgotten by a tenth
        self.launch_pace = max(fastest, LAUNCH_PACE_KEPT * self.launch_pace)
        wall = time.perf_counter() - t0
        if n and wall > 0:
            self._last = Stats(solver.t, solver.steps, solver.n_particles, solver.n_particles * n / wall,
                               (solver.t - sim0) / wall, solver.status, solver.reason)
        return n

    def _next_sample_t(self) -> float:
        """When the plot takes its next value: the first step at or past it samples."""
        if not self.settings.probes:
            return math.inf
        return self.series_t[-1] + self.settings["output.interval"] - 1e-12 if self.series_t else self.solver.t

    def _sample(self) -> None:
        """Keep the wave probe's value every output interval, for the live plot."""
        s, solver = self.settings, self.solver
        if not s.probes:
            return
        if self.series_t and solver.t < self.series_t[-1] + s["output.interval"] - 1e-12:
            return
        self.series_t.append(solver.t)
        self.series_eta.append(solver.measure()[0])
        if len(self.series_t) > SERIES_POINTS:
            del self.series_t[0], self.series_eta[0]

    # -- reading ------------------------------------------------------------
    def stats(self) -> Stats:
        st = self._last
        return Stats(self.solver.t, self.solver.steps, self.solver.n_particles, st.particle_steps_per_s,
                     st.sim_per_wall, self.solver.status, self.solver.reason)

    def reference(self, t) -> list[float] | None:
        """The linear elevation at the first probe (tank frame), while it applies.

        None once the amplitude or period was changed during the run, or for a scene
        whose first probe is not an elevation probe or whose tank does not move.
        """
        s = self.settings
        if not (self._reference_valid and s.probes and s.probes[0].type == "elevation"):
            return None
        linear = LinearSloshing(self.solver.initial.length, self.solver.initial.still_level,
                                s["motion.amplitude"], s["motion.period"], n_modes=30, g=s["physics.gravity"])
        return list(linear.elevation(s.probes[0].x, t))

    def numbers(self) -> dict[str, float]:
        return {name: float(self.settings[key]) for name, key in NUMBERS.items()}

    def scheme_numbers(self) -> list[str]:
        """The numbers that apply under the current scheme, in NUMBERS' order."""
        other = {n for scheme, names in SCHEME_NUMBERS.items() if scheme != self.settings["time.scheme"]
                 for n in names}
        return [name for name in NUMBERS if name not in other]

    def models(self) -> dict[str, str]:
        return {name: self.settings[_key(name)] for name in SWITCHES}


def _as_sections(values: dict) -> dict:
    out: dict = {}
    for key, value in values.items():
        section, name = key.split(".", 1)
        out.setdefault(section, {})[name] = value
    return out
