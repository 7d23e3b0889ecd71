"""What every pressure scheme's solver holds: the particles, the neighbour grid, the probes,
the tank motion, the clock and the run's status (`SolverBase`).

The schemes subclass it: `tisph.solver.Solver` (weakly compressible SPH) and
`tisph.dfsph.solver.DfsphSolver` (divergence-free SPH); `tisph.schemes.new_solver` picks one
by the scene's `time.scheme`.
"""
from __future__ import annotations

import numpy as np

from . import archs, backend
from .config import Settings
from .forces import RuntimeParams
from .grid import Grid
from .models import Models, turbulence
from .motion import Motion, motion_from_settings
from .particles import Particles
from .probes import ProbeSet
from .scene import build_particles
from .stepping.integrators import Integrator

# On CPU a parallel loop costs ~0.1 ms to dispatch (thread-pool wake-ups, measured on a
# 2-core VM); below these particle counts one thread is faster: for the force pass and the
# integrator, and for the memory-bound neighbour sort.
SERIAL_BELOW = 6000
SERIAL_SORT_BELOW = 60000
# What `restart(settings)` may change: numbers, model switches (a new combination compiles its
# variants), the integrator, bookkeeping; the rest shapes what a solver builds once.
RESTART_KEYS = frozenset("""scene.name scene.description physics.rho0 physics.gravity physics.gamma
    physics.coefsound physics.kernel physics.eos physics.viscosity physics.alpha physics.visco_bound_factor
    physics.nu physics.turbulence physics.cs physics.ci physics.body_force_x physics.density_diffusion
    physics.delta time.cfl time.coefdtmin time.integrator time.verlet_steps output.interval
    output.snapshot_interval output.checkpoint_interval domain.rho_min domain.rho_max domain.excluded_max
    dfsph.cfl dfsph.wave_cfl dfsph.dt_max dfsph.density_tolerance dfsph.divergence_tolerance
    dfsph.max_iterations""".split())


class SolverBase:
    """A 2-D tank of particles moved by `motion`, on one Taichi arch and precision.

    A scheme's constructor calls `_set_up` (with the cells' skin and the scalars it keeps
    per particle), then builds its passes and an `Integrator` (`self.integrator`: boundary
    motion and exclusions), then calls `_ready`.
    """

    extra_state: tuple[str, ...] = ()  # per-particle scalars the scheme keeps across sorts

    def _set_up(self, settings: Settings, arch: str, precision: str, parallel: bool | None,
                motion: Motion | None, skin: float) -> None:
        backend.init(arch, precision)
        arch, precision = backend.current()  # what `gpu` became, and f32 where its Vulkan has no f64
        archs.check_models(arch, precision, settings.values)
        self.real = backend.real()
        self.settings = settings
        self._initial_values = dict(settings.values)  # what `restart` returns to
        self.arch, self.precision = arch, precision
        self._motion_given = motion is not None
        self.motion = motion or motion_from_settings(settings)
        self.initial = build_particles(settings)
        self.particles = Particles(self.initial, self.real, shift=self.motion.position(0.0), extra=self.extra_state)
        cpu, n = arch == "cpu", self.particles.n
        self._serial = cpu and n < self.serial_below() if parallel is None else not parallel
        serial_sort = cpu and n < SERIAL_SORT_BELOW if parallel is None else not parallel
        period = self.initial.length if settings["domain.periodic_x"] else 0.0
        self.skin = 0.0 if period else skin  # a periodic x wraps positions, which old cells would not follow
        self.grid = Grid(self.particles, *self._domain_box(), cell_size=2.0 * settings.h + self.skin,
                         stable=cpu, serial=serial_sort, period_x=period)
        self.sorts = 0  # neighbour sorts so far
        self.models = Models.from_settings(settings)
        self.prm = RuntimeParams(self.real)
        self.set_runtime_params()

    def serial_below(self) -> int:
        """Below this many particles the scheme runs on one CPU thread (SERIAL_BELOW)."""
        return SERIAL_BELOW

    def launches_span_sorts(self) -> bool:
        """Whether one `advance` launch takes steps across neighbour sorts on one thread (the
        live window then steps beside its drawing: `tisph.live.pacing`).  WCSPH's launch ends at
        each sort, about every 10 steps."""
        return False

    def _ready(self) -> None:
        """The probes, the clock, the boundary in place, and the state `restart` returns to."""
        s = self.settings
        self.probes = ProbeSet(self.particles, self.grid, self.prm, s.probes, s["tank.height"], s.dp,
                               self.initial.still_level, self.real, self._serial)
        self.t = 0.0
        self.steps = 0
        self.dt = 0.0
        self.dt_floor_steps = 0
        self.excluded = [0] * len(Integrator.CAUSES)
        self.status, self.reason = "ok", ""
        self.integrator.place_boundary(self.motion.position(0.0), self.motion.velocity(0.0))
        self._initial_state, self._initial_skin = self.save_state(), self.skin

    def _restart_common(self, settings: Settings | None = None) -> None:
        """`restart`'s part every scheme shares: settings, motion, models, numbers, state;
        with `settings`, those become the solver's (`can_restart_as`)."""
        if settings is not None:
            if not self.can_restart_as(settings):
                raise ValueError("restart(settings): the settings differ in more than RESTART_KEYS")
            archs.check_models(self.arch, self.precision, settings.values)
            self.settings, self._initial_values = settings, dict(settings.values)
            self.initial = build_particles(settings)
            self.particles.load(self.initial, self.motion.position(0.0))
            self._initial_state = {**self._initial_state, "particles": self.particles.snapshot()}
        self.settings.values = dict(self._initial_values)
        if not self._motion_given:
            self.motion = motion_from_settings(self.settings)
        self.models = Models.from_settings(self.settings)
        self.set_runtime_params()
        self.load_state(self._initial_state)
        self.sorts = 0
        self.skin = self._initial_skin

    def can_restart_as(self, settings: Settings) -> bool:
        """Whether `settings` differ from this solver's only in RESTART_KEYS (or in a t_end over
        which the tank moves as far: the grid is sized so), with its probes and scene folder."""
        own = self._initial_values
        changed = {k for k in own.keys() | settings.values.keys() if own.get(k) != settings.values.get(k)}
        if self.motion.extent(settings["time.t_end"]) == self.motion.extent(own["time.t_end"]):
            changed.discard("time.t_end")
        return (changed <= RESTART_KEYS and settings.probes == self.settings.probes
                and str(settings.base_dir) == str(self.settings.base_dir))

    def _domain_box(self):
        s = self.settings
        wall = s["boundary.layers"] * s.dp
        margin = 2.0 * s.h
        s_min, s_max = self.motion.extent(s["time.t_end"])
        top = s["tank.height"] + wall + margin
        if not s["tank.lid"]:
            top += s["domain.margin_top"] * s["tank.height"]
        lo = (-wall + s_min - margin, -wall - margin)
        hi = (s["tank.length"] + wall + s_max + margin, top)
        return lo, hi

    def set_runtime_params(self) -> None:
        """Copy the numeric settings into the kernels' 0-D fields (no recompile)."""
        s = self.settings
        h = s.h
        self.prm.set(h=h, m=self.particle_mass(), rho0=s["physics.rho0"], c0=s.c0,
                     gamma=s["physics.gamma"], g=s["physics.gravity"], g_x=s["physics.body_force_x"],
                     alpha=s["physics.alpha"],
                     alpha_bound=s["physics.visco_bound_factor"], nu=s["physics.nu"], delta=s["physics.delta"],
                     eta2=0.01 * h * h, rho_min=s["domain.rho_min"], rho_max=s["domain.rho_max"],
                     cs=s["physics.cs"], ci=s["physics.ci"], sps_delta=turbulence.sps_delta(s.dp))
        self.dt_min = s["time.coefdtmin"] * h / s.c0

    def particle_mass(self) -> float:
        """The mass of a particle: rho0 dx dz, the lattice cell's (scene.InitialParticles.mass)."""
        return self.initial.mass(self.settings["physics.rho0"])

    def _choose_models(self, choices: dict[str, str]) -> None:
        """Record model choices by name (kernel="cubic") in the settings and `models`; each
        scheme then allocates what the new combination needs (`set_models`)."""
        from .config import PARAM_BY_KEY

        values = dict(self.settings.values)
        for name, value in choices.items():
            values[f"physics.{name}"] = PARAM_BY_KEY[f"physics.{name}"].check(value, "")
        self.settings.values = values
        self.models = Models.from_settings(self.settings)

    def set_number(self, name: str, value: float) -> None:
        """Change a runtime number (alpha, delta, ...) between steps; nothing recompiles."""
        self.prm.set(**{name: value})
        self._forces_fresh = False

    # the cure `tisph run` names when the fluid was compressed by more than 3 % (runner._warnings)
    COMPRESSION_CURE = ""

    def timed_methods(self) -> list[tuple[object, str, str]]:
        """(object, method name, phase) of what `tisph bench` times (bench.PHASES): the sort,
        the scheme's own passes (`_scheme_methods`) and the integrator's stages."""
        integ = self.integrator
        return ([(self.grid, "sort", "neighbour_search")] + self._scheme_methods()
                + [(integ, name, "integration") for name in
                   ("predictor", "corrector", "step", "drift", "new_exclusions", "back_to_level_n")
                   if hasattr(integ, name)])

    def summary_figures(self) -> dict:
        """The scheme's own figures for summary.json (none by default)."""
        return {}

    # -- the run's status -----------------------------------------------------
    def _exclusions_allowed(self) -> bool:
        new = self.integrator.new_exclusions()
        self.excluded = [a + b for a, b in zip(self.excluded, new)]
        limit = self.settings["domain.excluded_max"] * self.particles.n_fluid
        if sum(self.excluded) <= limit:
            return True
        causes = ", ".join(f"{n} {c}" for n, c in zip(self.excluded, Integrator.CAUSES) if n)
        self._fail(f"{sum(self.excluded)} fluid particles excluded ({causes}), "
                   f"more than domain.excluded_max = {self.settings['domain.excluded_max']:g}", self.steps + 1)
        return False

    def _fail(self, reason: str, step: int | None = None) -> bool:
        """Mark the run unstable; the state stays the last good one (step `self.steps`, time `self.t`)."""
        self.status = "unstable"
        self.reason = f"{reason} in step {self.steps + 1 if step is None else step}, from t = {self.t:.6g} s"
        return False

    # -- measuring ----------------------------------------------------------
    def tank_x(self) -> float:
        return self.motion.position(self.t)

    def save_state(self) -> dict:
        return {"particles": self.particles.snapshot(), "t": self.t, "steps": self.steps, "dt": self.dt,
                "dt_floor_steps": self.dt_floor_steps, "excluded": list(self.excluded),
                "status": self.status, "reason": self.reason}

    def load_state(self, saved: dict) -> None:
        self.particles.restore(saved["particles"])
        for key in ("t", "steps", "dt", "dt_floor_steps", "status", "reason"):
            setattr(self, key, saved[key])
        self.excluded = list(saved["excluded"])
        self._forces_fresh = False

    def warm_up(self) -> None:
        """Compile every kernel by taking a step, then one more with `advance`, and measuring;
        then restore the state."""
        saved = self.save_state()
        self.step()
        self.advance(max_steps=1)
        self.measure()
        self.load_state(saved)

    # -- figures ------------------------------------------------------------
    @property
    def n_particles(self) -> int:
        return self.particles.n

    def density_error(self) -> float:
        """max |rho / rho0 - 1| of the fluid now."""
        return float(self.integrator.density_error())

    def active_fluid(self) -> int:
        return self.particles.n_fluid - sum(self.excluded)

    def bytes_per_particle(self) -> float:
        extra = self.grid.bytes() + 8 * 3 * self.probes.n_points + self._scheme_bytes()
        return self.particles.bytes_per_particle() + extra / self.particles.n

    def snapshot_fields(self) -> dict[str, np.ndarray]:
        """Particle arrays in id order for a snapshot (pressure as of the last evaluation)."""
        d = self.particles.state.to_numpy()
        order = np.argsort(d["pid"])
        p = self.particles.p.to_numpy()[order]
        return {"x": d["x"][order], "v": d["v"][order], "rho": d["rho"][order], "p": p,
                "kind": d["kind"][order].astype(np.int8), "id": d["pid"][order].astype(np.int32)}

    def fluid_state(self) -> dict[str, np.ndarray]:
        """Fluid particles by id: x, v, rho, kind (for tests and analysis)."""
        d = self.particles.by_id()
        keep = d["pid"] >= self.particles.n_boundary
        return {k: a[keep] for k, a in d.items()}

