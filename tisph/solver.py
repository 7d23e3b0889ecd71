"""The WCSPH solver: the fused force pass and the integrator on `SolverBase`'s particles and grid."""
from __future__ import annotations

import math

from .config import Settings
from .forces import Interaction
from .models import viscosity
from .motion import Motion
from .solver_base import SolverBase
from .stepping.integrators import Integrator, Symplectic, Verlet
from .stepping.rules import cells_hold, cfl_time_step
from .stepping.stepper import BAD_TIME_STEP, EXCLUDED_PARTICLES, SORT_DUE_MID_STEP, STEPS_PER_LAUNCH, Stepper


# Cells are this fraction wider than the support 2h, so that later evaluations can reuse the
# cells of a sort while no particle has moved more than half of the excess (a particle moves
# ~0.2% of 2h in a step at dp = 0.008): a sort every ~10 steps instead of two a step.
CELL_SKIN = 0.02


class Solver(SolverBase):
    """Weakly compressible SPH in a moving 2-D tank (SPEC sections 3-6).

    `step()` advances one Symplectic (or Verlet) step with the variable time step; the
    state stays on the device, Python only launches kernels and reads back the
    time-step reductions.  `advance()` takes several steps, in one launch where it can.
    """

    def __init__(self, settings: Settings, arch: str = "cpu", precision: str = "f64",
                 parallel: bool | None = None, motion: Motion | None = None, symmetric: bool | None = None):
        """`parallel`: None picks by particle count (SERIAL_BELOW); True or False forces it (tests).
        `motion`: the tank motion, if not the settings' own (the live window's adjustable one).
        `symmetric`: the pair pass; None picks the symmetric one on CPU and gather on GPUs."""
        self._set_up(settings, arch, precision, parallel, motion, CELL_SKIN * 2.0 * settings.h)
        self._sorted_at = None  # (tank position S, particles.restores) at the last sort
        self._drift = math.inf  # bound on how far a fluid particle has moved since then
        cpu = arch == "cpu"
        symmetric = cpu if symmetric is None else symmetric
        # the symmetric pass lists the pairs within 2h + skin at each traversal, and visits only
        # those while the cells hold (no list without a skin: periodic x)
        self.interaction = Interaction(self.particles, self.grid, self.prm, self.real, self._serial, symmetric,
                                       list_radius=2.0 * settings.h + self.skin if self.skin > 0.0 else 0.0)
        self.interaction.allocate_for(self.models)
        self.integrator = self._make_integrator(settings["time.integrator"])
        self._euler_next = False  # a Verlet step that must be Euler (after a switch to Verlet)
        self._forces_fresh = False  # forces at the current state already evaluated
        self._stepper = self._make_stepper()
        self._ready()

    def restart(self, settings: Settings | None = None) -> None:
        """Back to what a new solver of the same settings would be: time 0, the initial
        particles, the settings' models, numbers, integrator and motion (a motion given to the
        constructor is kept as it is now).  The kernels stay compiled: tests share solvers so.

        `settings`: start over as a new solver of these (they may differ in RESTART_KEYS only:
        `can_restart_as`), the initial densities made anew."""
        self._restart_common(settings)
        self.interaction.allocate_for(self.models)
        name = self.settings["time.integrator"]
        if not isinstance(self.integrator, Verlet if name == "verlet" else Symplectic):
            self.integrator = self._make_integrator(name)
            self._stepper = self._make_stepper()
        self._sorted_at, self._drift = None, math.inf
        self._euler_next = False
        self.interaction.has_list = False
        self.integrator.place_boundary(self.motion.position(0.0), self.motion.velocity(0.0))

    COMPRESSION_CURE = "the sound speed is too low for this flow; raise physics.coefsound"

    def _scheme_methods(self) -> list[tuple[object, str, str]]:
        return [(self.interaction, "evaluate", "forces"), (self, "cfl_time_step", "time_step")]

    def set_models(self, **choices: str) -> None:
        """Switch models by name on a live solver, e.g. set_models(kernel="cubic").

        The choice reaches the kernels as a compile-time argument on the next call
        (one compile per new combination, cached after): never through an attribute
        read by ti.static, which would keep the first compiled branch.
        """
        self._choose_models(choices)
        self.interaction.allocate_for(self.models)
        self._forces_fresh = False

    def _make_integrator(self, name: str) -> Integrator:
        scheme = Verlet if name == "verlet" else Symplectic
        tank = (self.initial.length, self.initial.height, self.initial.dx, self.initial.dz,
                self.settings["tank.lid"])
        return scheme(self.particles, self.grid, self.prm, tank, self._serial)

    def _make_stepper(self) -> Stepper | None:
        """Several Symplectic steps a launch (`advance`), None under Verlet or without a
        neighbour list.  Built with the integrator, not on first use: Taichi makes new fields
        on the main thread only, and the live window steps in another (`tisph.live.pacing`)."""
        if not (isinstance(self.integrator, Symplectic) and self.interaction.listing):
            return None
        return Stepper(self.particles, self.interaction, self.integrator, self.prm, self._serial)

    def set_integrator(self, name: str) -> None:
        """Switch between "symplectic" and "verlet" on a live solver.

        Verlet keeps level n - 1 where Symplectic keeps level n, so its first step
        after a switch is an Euler step.
        """
        from .config import PARAM_BY_KEY

        name = PARAM_BY_KEY["time.integrator"].check(name, "")
        if name != self.settings["time.integrator"]:
            self.settings.values = {**self.settings.values, "time.integrator": name}
            self.integrator = self._make_integrator(name)
            self._stepper = self._make_stepper()  # it runs the integrator it was built with
            self._euler_next = True
            self._forces_fresh = False

    # -- stepping -----------------------------------------------------------
    def _evaluate(self, shift: float, sort: bool = False) -> None:
        """The fused force pass, after a neighbour sort unless the cells of the last one still hold.

        `shift`: the tank's position S now; `sort` forces a sort.
        """
        if sort or not self._cells_hold(shift):
            self.grid.sort()
            self.sorts += 1
            self._sorted_at, self._drift = (shift, self.particles.restores), 0.0
            self.interaction.evaluate(self.models)  # traverses the cells, and lists the pairs where it can
        else:  # a pair within 2h now was within 2h + skin at the last traversal, in neighbouring cells
            self.interaction.evaluate(self.models, listed=self.interaction.has_list)

    def _cells_hold(self, shift: float) -> bool:
        """Whether every pair within 2h still lies in neighbouring cells of the last sort.

        Since that sort a fluid particle has moved at most `_drift` (a bound summed stage by
        stage in `step`) and a wall particle exactly |S - S_sort|, so the separation of a pair
        has changed by at most twice the larger: that must fit in the skin by which the cells
        are wider than 2h.  Particles restored from outside (a checkpoint) or excluded make
        the cells stale.
        """
        if self._sorted_at is None or self._sorted_at[1] != self.particles.restores:
            return False
        return bool(cells_hold(self._drift, shift, self._sorted_at[0], self.skin))

    def cfl_time_step(self) -> float:
        """The time step the last force evaluation allows (`stepping.rules.cfl_time_step`)."""
        it = self.interaction
        return float(cfl_time_step(self.settings["time.cfl"], self.prm.get("h"), float(it.acc_max[None]),
                                   float(it.dt_cv_min[None]), self._viscous_limit()))

    def _time_step(self) -> float:
        dt = self.cfl_time_step()
        if not math.isfinite(dt) or dt <= 0.0:
            return float("nan")
        if dt < self.dt_min:
            self.dt_floor_steps += 1
            return self.dt_min
        return dt

    def _viscous_limit(self) -> float:
        return viscosity.time_step_limit(self.models.viscosity, self.settings.h, self.prm.get("nu"))

    def step(self) -> bool:
        """One time step (DualSPHysics' ComputeStep_Sym or _Ver); False once the run is unstable."""
        if self.status != "ok":
            return False
        motion, t = self.motion, self.t
        if not self._forces_fresh:
            self._evaluate(motion.position(t))  # forces at level n
        self._forces_fresh = False
        v_max = self.interaction.v_max[None]  # max |v^n| of the fluid
        dt = self._time_step()  # CFL limit from those forces
        if math.isnan(dt):
            return self._fail("the time step is not finite (forces blew up)")
        if isinstance(self.integrator, Verlet):
            euler = self._euler_next or self.steps % self.settings["time.verlet_steps"] == 0
            self._euler_next = False
            n_new = self.integrator.step(dt, motion.position(t + dt), motion.velocity(t + dt), int(euler))
            self._drift += dt * v_max + 0.5 * dt * dt * self.interaction.acc_max[None]  # dt v^n + dt^2 F^n / 2
        else:
            half = 0.5 * dt
            self.integrator.predictor(dt, motion.position(t + half), motion.velocity(t + half))
            self._drift += half * v_max  # x^{n+1/2} - x^n = dt/2 v^n
            self._evaluate(motion.position(t + half))  # forces at level n + 1/2
            n_new = self.integrator.corrector(dt, motion.position(t + dt), motion.velocity(t + dt))
            # x^{n+1} - x^{n+1/2} = dt/2 v^{n+1} = dt/2 (v^n + dt F^{n+1/2})
            self._drift += half * (v_max + dt * self.interaction.acc_max[None])
        if n_new:
            self._drift = math.inf  # excluded particles must leave the cells
        if n_new and not self._exclusions_allowed():
            self.integrator.back_to_level_n()  # keep the last good state
            return False
        self.t, self.dt, self.steps = t + dt, dt, self.steps + 1
        return True

    def advance(self, t_stop: float = math.inf, max_steps: int = STEPS_PER_LAUNCH) -> bool:
        """Steps until t >= t_stop or `max_steps` steps are taken, at least one; False once the
        run is unstable.  The steps between two sorts run in one launch (`Stepper`) on CPU,
        with the neighbour list, Symplectic and a motion with a `launch_form` (a sinusoid, the
        live window's, or none); otherwise, and for the step of a sort, this is `step()`."""
        if self.status != "ok":
            return False
        if (self._forces_fresh or self.motion.launch_form(self.t) is None
                or not isinstance(self.integrator, Symplectic)
                or not self.interaction.has_list or not self._cells_hold(self.motion.position(self.t))):
            return self.step()
        dt_viscous = min(self._viscous_limit(), 1e300)  # no inf: the kernel's fast math assumes none
        why, steps, floor_steps, t, dt_done, dt, self._drift = self._stepper.run(
            self.models, self.t, self._drift, t_stop, max_steps, self.settings["time.cfl"], self.dt_min, dt_viscous,
            self.skin, self._sorted_at[0], self.motion)
        self.steps += steps
        self.dt_floor_steps += floor_steps
        self.t = t
        if steps:
            self.dt = dt_done
        if why in (SORT_DUE_MID_STEP, BAD_TIME_STEP):
            self._forces_fresh = True  # the forces at level n: `step` goes on from them
        if why == EXCLUDED_PARTICLES:  # the step's corrector excluded particles: as `step` goes on
            self._drift = math.inf
            if not self._exclusions_allowed():
                self.integrator.back_to_level_n()
                return False
            self.t, self.dt, self.steps = t + dt, dt, self.steps + 1
        elif steps == 0:
            return self.step()
        return True

    def measure(self) -> list[float]:
        """Probe values at the current time, in the scene's declaration order."""
        self._evaluate(self.tank_x(), sort=True)  # the probes search fresh cells
        self._forces_fresh = True
        return self.probes.measure(self.models, self.tank_x())

    def _scheme_bytes(self) -> int:
        return self.interaction.bytes()
