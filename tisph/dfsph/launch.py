"""DFSPH's steps in one CPU launch, on one thread (below `DfsphSolver.serial_below()` particles).

At dp = 0.02 (variation 1, 3,510 particles) a step of `DfsphSolver.step` is ten launches and
five reads of a scalar: 1.35 ms of its 5.6 ms went outside the kernels (2 cores, 2026-12-21,
`benchmarks/step_profile.py --scheme dfsph`).  `SerialSteps.run` takes the steps in one launch
instead: the same passes in the same order, each the `ti.func` that a launch of `step` calls,
the time step by the same `stepping.rules.flow_time_step`, and the tank by its motion's
`launch_form` in f64 (`stepping.rules.tank_motion`), so that an f64 run reaches the same state
to the bit either way (tests/test_dfsph_launch.py).  In f32 the compiler contracts the
non-pressure pass differently inside the launch: the accelerations part in the last bit
(9e-10 m/s^2 after two steps at dp 0.02), and the runs by round-off from there.

The launch halts where Python must take over: a time step that is not finite, a solve that
failed or a list that overflowed (the state back at level n, as `step` leaves it), particles
excluded (Python decides whether the run goes on, and takes the rest of that step itself), or
`t_stop` or `max_steps` reached.
"""
import taichi as ti

from ..stepping.integrators import is_finite
from ..stepping.rules import flow_time_step, tank_motion

# A launch takes at most this many particle-steps, about a second of work (0.6-1.0 M particle-
# steps/s on one thread), so that a run notices a signal and shows its progress within that:
# 64 steps (`advance`'s default) at dp 0.02, 32 at dp 0.008.
PARTICLE_STEPS_PER_LAUNCH = 600_000
# why a launch halted
REACHED, BAD_TIME_STEP, DENSITY_FAILED, EXCLUDED_PARTICLES, OVERFLOW, DIVERGENCE_FAILED = range(6)
DENSITY, DIVERGENCE = 0, 1  # the solves' rows in `iterations` and `error` (solver.SOLVES' order)


@ti.data_oriented
class SerialSteps:
    """DFSPH steps in one launch on one thread; see the module docstring."""

    def __init__(self, ps, grid, passes, solve, integrator, real, worst: float, density_passes: int):
        """`worst`: a solve goes on while one error is above this many tolerances; the density
        solve releases particles in tension `density_passes` times at most (solver.WORST,
        solver.DENSITY_PASSES)."""
        self.ps, self.grid, self.passes, self.solve, self.integrator = ps, grid, passes, solve, integrator
        self.real, self.worst, self.density_passes = real, worst, density_passes
        self.halted = ti.field(ti.i32, ())  # why the launch halted
        self.steps = ti.field(ti.i32, ())  # steps completed
        self.sorts = ti.field(ti.i32, ())
        self.overflow = ti.field(ti.i32, ())  # particles past the list's length, at an OVERFLOW
        # the clock in f64 whatever the precision, as in Python: the time, the halted step's dt
        # and the last completed step's
        self.t, self.dt, self.dt_done = (ti.field(ti.f64, ()) for _ in range(3))
        self.iterations = ti.field(ti.i32, (2, 3))  # each solve's steps, iterations, most in a step
        self.error = ti.field(ti.f64, 2)  # each solve's last mean error
        self.cap_hits = ti.field(ti.i32, ())

    def run(self, models, t: float, t_stop: float, max_steps: int, cfl: float, dp: float, dt_max: float,
            tolerances: tuple[float, float], cap: int, motion) -> dict:
        """Steps from time t, the list fresh; returns what the launch did (see `_run`)."""
        moving, amplitude, omega, phase = motion.launch_form(t)
        self.t[None] = t
        max_steps = min(max_steps, max(1, PARTICLE_STEPS_PER_LAUNCH // self.ps.n))
        self._run(models, max_steps, min(t_stop, 1e300), cfl, dp, dt_max, tolerances[0], tolerances[1], cap,
                  moving, amplitude, omega, phase)  # no inf: the kernel's fast math assumes none
        return {"why": self.halted[None], "steps": self.steps[None], "sorts": self.sorts[None],
                "t": self.t[None], "dt": self.dt[None], "dt_done": self.dt_done[None],
                "overflow": self.overflow[None], "iterations": self.iterations.to_numpy(),
                "error": self.error.to_numpy(), "cap_hits": self.cap_hits[None]}

    @ti.kernel
    def _run(self, models: ti.template(), max_steps: ti.i32, t_stop: ti.f64, cfl: ti.f64, dp: ti.f64,
             dt_max: ti.f64, tol_density: ti.f64, tol_divergence: ti.f64, cap: ti.i32, moving: ti.i32,
             amplitude: ti.f64, omega: ti.f64, phase: ti.f64):
        """Steps until t >= t_stop or `max_steps` steps, at least one, or a halt."""
        self.steps[None], self.sorts[None], self.overflow[None], self.cap_hits[None] = 0, 0, 0, 0
        for k, j in ti.static(ti.ndrange(2, 3)):
            self.iterations[k, j] = 0
        why = -1
        while why < 0:
            why = self._step(models, cfl, dp, dt_max, tol_density, tol_divergence, cap,
                             moving, amplitude, omega, phase)
            if why < 0:
                self.steps[None] += 1
                self.dt_done[None] = self.dt[None]
                if self.steps[None] >= max_steps or self.t[None] >= t_stop:
                    why = REACHED
        self.halted[None] = why

    @ti.func
    def _step(self, models: ti.template(), cfl, dp, dt_max, tol_density, tol_divergence, cap,
              moving, amplitude, omega, phase):
        """One `DfsphSolver.step` up to the drift, then `_after_drift`; -1, or why it halted."""
        p, real = self.passes, self.real
        why = -1
        if ti.static(models.turbulent):
            p._stress(models)
        p._non_pressure(models)
        dt = flow_time_step(cfl, dp, ti.cast(p.v_max[None], ti.f64), ti.cast(p.acc_max[None], ti.f64), dt_max)
        if not (is_finite(dt) and dt > 0.0):
            why = BAD_TIME_STEP  # Python's step decides, from the same passes
        else:
            self.dt[None] = dt
            p._accelerate(ti.cast(dt, real))
            if not self._solve(DENSITY, dt, self.ps.state.q, False, tol_density, cap):
                self.integrator._back_to_level_n()
                why = DENSITY_FAILED
            else:
                shift, tank_v = tank_motion(self.t[None] + dt, moving, amplitude, omega, phase)
                if self.integrator._drift(ti.cast(dt, real), ti.cast(shift, real), ti.cast(tank_v, real)) > 0:
                    why = EXCLUDED_PARTICLES  # Python decides whether the run goes on
                else:
                    why = self._after_drift(models, dt, tol_divergence, cap)
        return why

    @ti.func
    def _after_drift(self, models: ti.template(), dt, tolerance, cap):
        """The sort, the list at the new positions, the divergence solve, the clock, the pressure."""
        why = -1
        self.grid._sort()
        self.sorts[None] += 1
        overflow = self.passes._neighbours(models)
        if overflow > 0:
            self.overflow[None] = overflow
            self.integrator._back_to_level_n()
            why = OVERFLOW
        elif not self._solve(DIVERGENCE, dt, self.ps.state.q_v, True, tolerance, cap):
            self.integrator._back_to_level_n()
            why = DIVERGENCE_FAILED
        else:
            self.t[None] += dt
            self.passes._pressure(self.ps.state.q, self.ps.state.q_v)
        return why

    @ti.func
    def _solve(self, k: ti.template(), dt, q: ti.template(), divergence: ti.template(), tolerance, cap):
        """`DfsphSolver._solve` of solve k: 1, or 0 if it hit the cap far from the tolerance."""
        real, solve = self.real, self.solve
        scale = dt * dt
        passes = self.density_passes
        if ti.static(divergence):
            scale, passes = dt, 1
        done = solve._solve(ti.cast(dt, real), q, divergence, ti.cast(scale, real), ti.cast(tolerance, real),
                            ti.cast(self.worst * tolerance, real), cap, passes)
        error = ti.cast(solve.error[None], ti.f64)
        solve._finish(ti.cast(dt, real))
        self.iterations[k, 0] += 1
        self.iterations[k, 1] += done
        self.iterations[k, 2] = ti.max(self.iterations[k, 2], done)
        self.error[k] = error
        ok = 1
        if error > tolerance:
            self.cap_hits[None] += 1
            if not is_finite(error) or error > 100.0 * tolerance:
                ok = 0
        return ok
