"""Several Symplectic steps in one CPU launch (issue 9).

On CPU every parallel loop is a hand-over to Taichi's thread pool, whose workers sleep
between loops and must be woken (0.05-0.4 ms on a 2-core VM), and every launch costs
~50 us of Python.  `Solver.step` has four parallel loops a step (two listed force
evaluations, the predictor, the corrector) and reads the time-step reductions in between.
`Stepper` instead takes the steps between two neighbour sorts in one launch.  Its workers
stay awake and go from stage to stage:

    stage 4k:     the forces at level n      (the listed pass, `Interaction.listed_chunk`)
    stage 4k + 1: the predictor              (`Symplectic.predict`)
    stage 4k + 2: the forces at level n + 1/2
    stage 4k + 3: the corrector              (`Symplectic.correct`)

With a turbulence model each force stage follows a stage of its own that gives every
particle its stress from the velocity gradient (`Interaction.listed_stress_chunk`):
six stages a step.

A stage's particles are taken from a queue in chunks.  The worker that finishes a stage's
last chunk does what Python does between the kernels of `Solver.step` (the time step, the
tank's position, the drift bound on the cells, the exclusions) and then releases the next
stage, or halts the launch where Python must take over: a sort is due, the time step is
not finite, particles were excluded, or `t_stop` or `max_steps` is reached.  A worker only
waits once its stage's queue is empty, for chunks other running workers hold, so the wait
ends on one thread or many (the argument of the symmetric pass' phases).

The arithmetic is `Solver.step`'s, in the same order and in f64 for the clock, so that a
run gives the same probes with either (`tests/test_stepper.py`).
"""

import taichi as ti

from ..forces import CHUNK
from .integrators import is_finite
from .rules import cells_hold, cfl_time_step, tank_motion

STEPS_PER_LAUNCH = 64  # at most; a launch also ends at a sort, about every 10 steps at dp = 0.008
# and at most about a second of work (at ~4 M particle-steps/s), so that a run notices a
# signal and shows its progress within that: 64 steps at dp = 0.008, 14 at dp = 0.002
PARTICLE_STEPS_PER_LAUNCH = 4_000_000
# why a launch halted
REACHED, SORT_DUE, SORT_DUE_MID_STEP, BAD_TIME_STEP, EXCLUDED_PARTICLES = range(5)
STRESS = -1  # the kind of a turbulence model's stress stage (the others are 0-3, as above)
MAX_STAGES = 6  # a step's stages with a turbulence model, 4 without


@ti.data_oriented
class Stepper:
    """Symplectic steps with the listed pass, in one launch; see the module docstring."""

    def __init__(self, ps, interaction, integrator, prm, serial: bool):
        self.ps, self.interaction, self.integrator, self.prm = ps, interaction, integrator, prm
        self.serial = serial
        self.chunks = (ps.n + CHUNK - 1) // CHUNK
        assert self.chunks > 0, "a stage without particles would never finish"
        self.worker_slots = interaction.worker_slots
        self.stage = ti.field(ti.i32, ())
        self.halted = ti.field(ti.i32, ())  # 1 + the reason, once the launch halts
        self.taken = ti.field(ti.i32, MAX_STAGES * STEPS_PER_LAUNCH)  # each stage's queue of chunks,
        self.done = ti.field(ti.i32, MAX_STAGES * STEPS_PER_LAUNCH)  # and how many of them are done
        self.steps = ti.field(ti.i32, ())  # steps this launch completed
        self.floor_steps = ti.field(ti.i32, ())  # of them, steps at the time-step floor
        # the clock and the cells' drift bound in f64 whatever the precision, as in Python
        self.t, self.dt, self.drift = (ti.field(ti.f64, ()) for _ in range(3))
        self.dt_done = ti.field(ti.f64, ())  # the last completed step's
        self.v_max_n = ti.field(ti.f64, ())  # max |v^n|, for the drift of the corrector
        self.tank = ti.field(ti.f64, 4)  # the tank's S and dS/dt at t + dt/2 and at t + dt

    def run(self, models, t: float, drift: float, t_stop: float, max_steps: int, cfl: float, dt_min: float,
            dt_viscous: float, skin: float, sorted_at: float, motion):
        """Steps from time t (forces not yet evaluated, the cells of the last sort holding at S(t)).

        Returns (why it halted, steps completed, of them at the time-step floor, t, the last
        completed step's dt, the dt of the step that excluded particles, drift).
        """
        moving, amplitude, omega, phase = motion.launch_form(t)
        self.t[None], self.drift[None] = t, drift
        max_steps = min(max_steps, STEPS_PER_LAUNCH, max(1, PARTICLE_STEPS_PER_LAUNCH // self.ps.n))
        self._run(models, max_steps, t_stop, cfl, dt_min, dt_viscous, skin, sorted_at,
                  moving, amplitude, omega, phase)
        return (self.halted[None] - 1, self.steps[None], self.floor_steps[None], self.t[None], self.dt_done[None],
                self.dt[None], self.drift[None])

    @ti.func
    def _kind(self, models: ti.template(), phase):
        """The kind of stage `phase` of a step: 0-3 as in the module docstring, or STRESS.  With
        a turbulence model the step is stress, forces at n, predictor, stress, forces at n + 1/2,
        corrector."""
        kind = phase
        if ti.static(models.turbulent):
            kind = STRESS
            if phase % 3 != 0:
                kind = phase - 1 - phase // 3
        return kind

    @ti.func
    def _halt(self, reason):
        self.halted[None] = reason + 1

    @ti.kernel
    def _run(self, models: ti.template(), max_steps: ti.i32, t_stop: ti.f64, cfl: ti.f64, dt_min: ti.f64,
             dt_viscous: ti.f64, skin: ti.f64, sorted_at: ti.f64, moving: ti.i32, amplitude: ti.f64,
             omega: ti.f64, phase: ti.f64):
        self.stage[None], self.halted[None], self.steps[None], self.floor_steps[None] = 0, 0, 0, 0
        ti.loop_config(serialize=True)
        for k in range(MAX_STAGES * STEPS_PER_LAUNCH):
            self.taken[k], self.done[k] = 0, 0
        self.interaction.clear_reductions()
        per_step = ti.static(MAX_STAGES if models.turbulent else 4)
        ti.loop_config(serialize=self.serial)
        for _ in range(self.worker_slots):
            consts = self.interaction.pair_constants(models)
            rho0 = self.prm.rho0[None]
            stage = ti.atomic_add(self.stage[None], 0)  # atomic reads: never hoisted out of the waits
            while ti.atomic_add(self.halted[None], 0) == 0:
                chunk = ti.atomic_add(self.taken[stage], 1)
                kind = self._kind(models, stage % per_step)
                while chunk < self.chunks:
                    begin = chunk * CHUNK
                    self._stage_chunk(models, consts, rho0, kind, begin, ti.min(begin + CHUNK, self.ps.n))
                    if ti.atomic_add(self.done[stage], 1) == self.chunks - 1:  # the stage's last chunk
                        if kind != STRESS:
                            self._between_stages(kind, max_steps, t_stop, cfl, dt_min, dt_viscous, skin,
                                                 sorted_at, moving, amplitude, omega, phase)
                        ti.atomic_add(self.stage[None], 1)  # after the stores above: releases the next stage
                    chunk = ti.atomic_add(self.taken[stage], 1)
                while ti.atomic_add(self.stage[None], 0) == stage:
                    pass
                stage = ti.atomic_add(self.stage[None], 0)

    @ti.func
    def _stage_chunk(self, models: ti.template(), consts, rho0, kind, begin, end):
        ig = self.integrator
        if kind == STRESS:
            if ti.static(models.turbulent):
                self.interaction.listed_stress_chunk(models, consts, begin, end)
        elif kind == 0 or kind == 2:
            self.interaction.listed_chunk(models, consts, begin, end)
        else:  # the stage's numbers rounded to the working precision, as kernel arguments are
            real = self.interaction.real
            dt = ti.cast(self.dt[None], real)
            if kind == 1:
                half, shift, tank_v = 0.5 * dt, ti.cast(self.tank[0], real), ti.cast(self.tank[1], real)
                for i in range(begin, end):
                    ig.predict(i, half, shift, tank_v, rho0)
            else:
                shift, tank_v = ti.cast(self.tank[2], real), ti.cast(self.tank[3], real)
                for i in range(begin, end):
                    ig.correct(i, dt, shift, tank_v, rho0)

    @ti.func
    def _between_stages(self, kind, max_steps, t_stop, cfl, dt_min, dt_viscous, skin, sorted_at, moving,
                        amplitude, omega, phase):
        """What `Solver.step` does in Python after stage `kind` (one worker, the stage complete)."""
        it = self.interaction
        t = self.t[None]
        if kind == 0:  # the time step from the forces at level n (`Solver._time_step`)
            acc_max = ti.cast(it.acc_max[None], ti.f64)
            dt_cv = ti.cast(it.dt_cv_min[None], ti.f64)
            dt: ti.f64 = 0.0
            # dt stays 0, a hand-over to `step`, for a blown-up |F| or with no fluid (dt_cv = 1e30)
            if is_finite(acc_max) and is_finite(dt_cv):
                dt = cfl_time_step(cfl, ti.cast(self.prm.h[None], ti.f64), acc_max, dt_cv, dt_viscous)
            if not dt > 0.0:
                self._halt(BAD_TIME_STEP)  # Python's step decides, from the same reductions
            else:
                floor = 0
                if dt < dt_min:
                    floor, dt = 1, dt_min
                half = 0.5 * dt
                v_max = ti.cast(it.v_max[None], ti.f64)
                drift = self.drift[None] + half * v_max  # x^{n+1/2} - x^n = dt/2 v^n
                s_half, v_half = tank_motion(t + half, moving, amplitude, omega, phase)
                if not cells_hold(drift, s_half, sorted_at, skin):
                    self._halt(SORT_DUE_MID_STEP)  # the forces at level n stay for Python's step
                else:
                    self.dt[None], self.drift[None], self.v_max_n[None] = dt, drift, v_max
                    self.floor_steps[None] += floor
                    self.tank[0], self.tank[1] = s_half, v_half
        elif kind == 1:
            it.clear_reductions()
        elif kind == 2:
            self.tank[2], self.tank[3] = tank_motion(t + self.dt[None], moving, amplitude, omega, phase)
            self.integrator.clear_exclusions()
        else:
            dt = self.dt[None]
            # x^{n+1} - x^{n+1/2} = dt/2 v^{n+1} = dt/2 (v^n + dt F^{n+1/2})
            self.drift[None] += 0.5 * dt * (self.v_max_n[None] + dt * ti.cast(it.acc_max[None], ti.f64))
            excluded = 0
            for c in ti.static(range(len(self.integrator.CAUSES))):
                excluded += self.integrator.excluded[c]
            if excluded > 0:
                self._halt(EXCLUDED_PARTICLES)  # Python decides whether the run goes on
            else:
                t += dt
                self.t[None], self.dt_done[None] = t, dt
                self.steps[None] += 1
                if self.steps[None] >= max_steps or t >= t_stop:
                    self._halt(REACHED)
                else:
                    shift, _ = tank_motion(t, moving, amplitude, omega, phase)
                    if not cells_hold(self.drift[None], shift, sorted_at, skin):
                        self._halt(SORT_DUE)
                    else:
                        it.clear_reductions()
