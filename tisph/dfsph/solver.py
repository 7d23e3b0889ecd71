"""`DfsphSolver`: divergence-free SPH (Bender & Koschier 2015, 2017) in the moving tank.

One step (SPEC section 9, the 2015 order), from positions whose cells, list, density and
factor are fresh:

1. the non-pressure accelerations (gravity, viscosity, turbulence) and the time step from
   the flow (`stepping.rules.flow_time_step`); v* = v + dt a;
2. the density solve (`solve.PressureSolve`, from the last step's pressure): the pressure
   whose push leaves a predicted mean density error within `dfsph.density_tolerance`;
3. x += dt v; the walls move with the tank; failed fluid particles are excluded;
4. a neighbour sort, then the list, density and factor at the new positions;
5. the divergence solve: the pressure whose push leaves a mean D rho / Dt within
   `dfsph.divergence_tolerance` (from 0.95 of the last step's, by conjugate residuals).

There is no equation of state, so `physics.eos`, `physics.density_diffusion`,
`time.integrator` and `time.cfl` do not apply; the artificial viscosity uses c0.
"""
import math

import numpy as np
import taichi as ti

from ..config import Settings
from ..models import kernels, viscosity
from ..motion import Motion
from ..scene import FLUID
from ..solver_base import SolverBase
from ..stepping.integrators import Integrator
from ..stepping.rules import flow_time_step
from . import launch
from .passes import PressurePasses
from .solve import PressureSolve

STEPS_PER_ADVANCE = 64  # `advance`'s default step count, as WCSPH's launch
FORCING_STEPS = 100  # at least this many steps a period of the tank's motion
SOLVES = ("density", "divergence")
WORST = 10.0  # a solve also goes on while one particle's error is above this many tolerances
# The density solve takes the particles whose pressure came out negative (tension at the free
# surface) off its set and solves again, this many passes at most; the divergence solve, one
# pass, keeps its negative pressures (without them, as Bender & Koschier's one-sided update,
# p_low's error against the dp 0.005 WCSPH run grew from 233 to 1088 Pa at dp 0.02, 0-3 s).
DENSITY_PASSES = 3
# On one CPU thread the steps run in one launch (`launch.SerialSteps`).  On the 2-core VM that
# beat Taichi's thread pool at every size measured up to 18,396 particles (1.65x at dp 0.008,
# 1.50x at dp 0.012) and tied it at 45,012 (dp 0.005; benchmarks/dfsph_launch.py, 2026-12-21),
# so a run takes one thread below this many particles over the pool's threads: 30,000 on two.
ONE_THREAD_PARTICLES = 60_000


@ti.data_oriented
class Drift(Integrator):
    """x += dt v of the fluid, and the walls where the tank is; exclusions as WCSPH's.

    The summed density is no state, and falls below rho0 at the free surface by the missing
    neighbours, so it is not checked against [rho_min, rho_max]."""

    @ti.kernel
    def drift(self, dt: float, shift: float, tank_v: float) -> ti.i32:
        """`_drift` as a launch of its own."""
        return self._drift(dt, shift, tank_v)

    @ti.func
    def _drift(self, dt, shift, tank_v):
        """Returns how many fluid particles it excluded (`excluded` holds them by cause)."""
        rho0 = self.prm.rho0[None]
        self.clear_exclusions()
        n_new = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            kind = self.ps.state.kind[i]
            if kind == FLUID:
                v = self.ps.state.v[i]
                n_new += self._finish_fluid(i, self.ps.state.x[i] + dt * v, v, rho0, shift)
            elif kind >= 0:
                self._move_boundary(i, shift, tank_v)
        return n_new


def lattice_mass(settings: Settings, dx: float, dz: float) -> float:
    """The mass that makes the summed density of a full dx x dz lattice rho0: rho0 / sum_l W(x_l)
    (the lattice sums to 1.0105 / (dx dz) with Wendland at h = 1.3 dp, not 1)."""
    h = settings.h
    reach = int(math.ceil(2.0 * h / min(dx, dz))) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    w, _ = kernels.evaluate(settings["physics.kernel"], np.hypot(i * dx, j * dz).ravel(), h)
    return settings["physics.rho0"] / float(w.sum())


class DfsphSolver(SolverBase):
    """Divergence-free SPH: the same particles, walls, motion, probes and outputs as `Solver`."""

    extra_state = ("q", "q_v")  # p / rho^2 of the two solves: the next step's warm start
    COMPRESSION_CURE = ("the solves' tolerances are too loose for this flow; lower dfsph.density_tolerance "
                        "and dfsph.divergence_tolerance")

    def __init__(self, settings: Settings, arch: str = "cpu", precision: str = "f64",
                 parallel: bool | None = None, motion: Motion | None = None, symmetric: bool | None = None):
        """As `Solver`'s; `symmetric` has no meaning here (one gather over the list)."""
        self._set_up(settings, arch, precision, parallel, motion, skin=0.0)
        self._hydrostatic_warm_start()
        self.passes = PressurePasses(self.particles, self.grid, self.prm, self.real, self._serial)
        self.passes.allocate_for(self.models)
        self.solver = PressureSolve(self.particles, self.passes, self.prm, self.real, self._serial)
        tank = (self.initial.length, self.initial.height, self.initial.dx, self.initial.dz, settings["tank.lid"])
        self.integrator = Drift(self.particles, self.grid, self.prm, tank, self._serial)
        self.launch = launch.SerialSteps(self.particles, self.grid, self.passes, self.solver, self.integrator,
                                         self.real, WORST, DENSITY_PASSES)
        self._fresh = False  # the cells, list, density and factor belong to the positions
        self._clear_figures()
        self._ready()

    def serial_below(self) -> int:
        """ONE_THREAD_PARTICLES over the CPU threads (`TI_CPU_MAX_NUM_THREADS`, else the cores)."""
        from taichi.lang import impl

        return ONE_THREAD_PARTICLES // max(1, impl.current_cfg().cpu_max_num_threads)

    def launches_span_sorts(self) -> bool:
        """On one CPU thread a launch takes its steps sorts and all (`launch.SerialSteps`)."""
        return self._serial and self.motion.launch_form(self.t) is not None

    def _hydrostatic_warm_start(self) -> None:
        """q = g depth / rho0 below the still level (p = rho0 g depth), walls too (they are
        solved): the first step's warm start.  Before any sort the state is in id order, as
        `initial` is."""
        ini, s = self.initial, self.settings
        depth = np.clip(ini.still_level - ini.x[:, 1], 0.0, None)
        q = s["physics.gravity"] * depth / s["physics.rho0"]
        self.particles.state.q.from_numpy(q.astype(self.particles.np_real))

    def _clear_figures(self) -> None:
        self.iterations = {name: [0, 0, 0] for name in SOLVES}  # steps, iterations, most in a step
        self.last_error = {name: 0.0 for name in SOLVES}
        self.cap_hits = 0

    def particle_mass(self) -> float:
        return lattice_mass(self.settings, self.initial.dx, self.initial.dz)

    def restart(self, settings: Settings | None = None) -> None:
        """Back to time 0 and the settings' models and numbers, the kernels kept (as `Solver.restart`)."""
        self._restart_common(settings)
        if settings is not None:  # new particles: a new warm start, kept as the state to return to
            self._hydrostatic_warm_start()
            self._initial_state = {**self._initial_state, "particles": self.particles.snapshot()}
        self.passes.allocate_for(self.models)
        self._clear_figures()
        self.integrator.place_boundary(self.motion.position(0.0), self.motion.velocity(0.0))

    def load_state(self, saved: dict) -> None:
        super().load_state(saved)
        self._fresh = False

    def warm_up(self) -> None:
        """`SolverBase.warm_up`, and the solves' figures cleared of its steps."""
        super().warm_up()
        self._clear_figures()

    def set_models(self, **choices: str) -> None:
        """Switch models by name (as `Solver.set_models`); the pressure solve has none to switch."""
        self._choose_models(choices)
        self.passes.allocate_for(self.models)

    def set_integrator(self, name: str) -> None:
        """Record `time.integrator`; DFSPH has one integration of its own (the step above)."""
        from ..config import PARAM_BY_KEY

        self.settings.values = {**self.settings.values, "time.integrator": PARAM_BY_KEY["time.integrator"].check(name, "")}

    # -- stepping -----------------------------------------------------------
    def _refresh(self) -> bool:
        """Sort, then list, sum the density and the factor; False (and the run failed) on overflow."""
        self.grid.sort()
        self.sorts += 1
        overflow = self.passes.neighbours(self.models)
        self._fresh = True
        return self._overflowed(overflow) if overflow else True

    def _overflowed(self, overflow: int) -> bool:
        return self._fail(f"{overflow} fluid particles had more than {self.passes.max_neighbours} neighbours "
                          "within 2h (the fluid is compressed: lower dfsph.cfl or dfsph.density_tolerance)")

    def _not_converged(self, name: str) -> bool:
        """The run fails: solve `name` hit the iteration cap far from its tolerance."""
        error, cap = self.last_error[name], self.settings["dfsph.max_iterations"]
        what = (f"mean density error {100 * error:.3g}%" if name == "density"
                else f"mean |D rho / Dt| / rho0 {error:.3g} 1/s")
        return self._fail(f"the {name} solve did not converge: {what} after {cap} iterations "
                          "(raise dfsph.max_iterations, or lower dfsph.cfl or dfsph.dt_max)")

    def flow_time_step(self) -> float:
        """The step `stepping.rules.flow_time_step` allows after the last non-pressure pass, at
        most `dt_max_now`."""
        s = self.settings
        return float(flow_time_step(s["dfsph.cfl"], s.dp, float(self.passes.v_max[None]),
                                    float(self.passes.acc_max[None]), self.dt_max_now()))

    def dt_max_now(self) -> float:
        """The largest step: `dfsph.dt_max`, the viscous limit, FORCING_STEPS a period of the
        tank's motion, and `dfsph.wave_cfl` dp / sqrt(g depth), a Courant number on the speed
        of the longest surface waves.  The surface is where the solves change from p = 0 to
        p solved, and it moves with the step: variation 1 at dp = 0.008 (0.6 m deep, wave_cfl
        0.4 at 1.3 ms) ran 0-3 s with quiet pressures (p_low 54 Pa row to row) and no solve at
        its cap; at 5 ms (1.5) the bottom rows ran at 0.5-1.3 m/s in still water."""
        s = self.settings
        dt_max = min(s["dfsph.dt_max"], viscosity.time_step_limit(self.models.viscosity, s.h, self.prm.get("nu")))
        period = getattr(self.motion, "period", None)
        if period:
            dt_max = min(dt_max, period / FORCING_STEPS)
        g_depth = s["physics.gravity"] * s["fluid.depth"]
        if g_depth > 0.0:
            dt_max = min(dt_max, s["dfsph.wave_cfl"] * s.dp / math.sqrt(g_depth))
        return dt_max

    def _solve(self, name: str, dt: float, q, divergence: bool, tolerance: float) -> bool:
        """Solve one constraint to its tolerance from the warm start in `q`, then push the fluid
        (`solve.PressureSolve`); False if it hit the iteration cap far from the tolerance."""
        solve, cap = self.solver, self.settings["dfsph.max_iterations"]
        scale = dt if divergence else dt * dt  # the residual's units to those of the tolerance
        worst, passes = WORST * tolerance, 1 if divergence else DENSITY_PASSES
        if self._serial:  # one launch: at small n the launches cost more than the passes
            done = solve.solve(dt, q, divergence, scale, tolerance, worst, cap, passes)
            error = float(solve.error[None])
        else:
            error, done = solve.begin(dt, q, divergence, scale), 0
            for left in range(passes - 1, -1, -1):
                while (error > tolerance or solve.worst[None] > worst) and done < cap:
                    error = solve.iterate(q, scale, divergence)
                    done += 1
                if not left or not solve.release(q):
                    break
                error = solve.rescore(q, scale)
        solve.finish(dt)
        self._tally(name, 1, done, done, error)
        if error > tolerance:
            self.cap_hits += 1
            if not math.isfinite(error) or error > 100.0 * tolerance:
                return False
        return True

    def _back_to_level_n(self) -> None:
        """The state at the start of the failed step (kept by `accelerate`): a failed run keeps
        its last good state."""
        self.integrator.back_to_level_n()
        self._fresh = False

    def step(self) -> bool:
        """One DFSPH step (the module docstring); False once the run is unstable.  The step is
        never shortened to land on an output time, as WCSPH's is not: the output interval
        would set dt (10 ms rows made dp = 0.02's 4.1 ms steps 3.3 ms)."""
        if self.status != "ok":
            return False
        if not self._fresh and not self._refresh():
            return False
        s, p, ps, motion, t = self.settings, self.passes, self.particles, self.motion, self.t
        if self.models.turbulent:
            p.stress(self.models)
        p.non_pressure(self.models)  # in the world frame: the walls move, no inertial force
        dt = self.flow_time_step()
        if not math.isfinite(dt) or dt <= 0.0:
            return self._fail("the time step is not finite (the velocities blew up)")
        p.accelerate(dt)
        if not self._solve("density", dt, ps.state.q, False, s["dfsph.density_tolerance"]):
            self._back_to_level_n()
            return self._not_converged("density")
        n_new = self.integrator.drift(dt, motion.position(t + dt), motion.velocity(t + dt))
        return self._after_drift(dt, n_new > 0)

    def _after_drift(self, dt: float, excluded: bool) -> bool:
        """The rest of a step once the fluid has drifted (`excluded`: some particles were): the
        exclusion limit, the sort and list, the divergence solve, the clock, the pressure."""
        ps = self.particles
        if excluded and not self._exclusions_allowed():
            self._back_to_level_n()
            return False
        if not self._refresh():
            self._back_to_level_n()
            return False
        if not self._solve("divergence", dt, ps.state.q_v, True, self.settings["dfsph.divergence_tolerance"]):
            self._back_to_level_n()
            return self._not_converged("divergence")
        self.t, self.dt, self.steps = self.t + dt, dt, self.steps + 1
        self.passes.pressure(ps.state.q, ps.state.q_v)  # `p` is not permuted by the sorts: the live colours read it
        return True

    def advance(self, t_stop: float = math.inf, max_steps: int = STEPS_PER_ADVANCE) -> bool:
        """Steps until t >= t_stop or `max_steps` steps are taken, at least one; False once the
        run is unstable.  On one CPU thread, with a motion that has a `launch_form`, the steps
        run in one launch (`launch.SerialSteps`); otherwise one `step()` at a time."""
        if self.status != "ok":
            return False
        if not self.launches_span_sorts():
            for _ in range(max(1, max_steps)):
                if not self.step():
                    return False
                if self.t >= t_stop:
                    break
            return True
        if not self._fresh and not self._refresh():
            return False
        s = self.settings
        done = self.launch.run(self.models, self.t, t_stop, max(1, max_steps), s["dfsph.cfl"], s.dp,
                               self.dt_max_now(), (s["dfsph.density_tolerance"], s["dfsph.divergence_tolerance"]),
                               s["dfsph.max_iterations"], self.motion)
        self._count(done)
        why = done["why"]
        if why == launch.REACHED:
            return True
        if why == launch.BAD_TIME_STEP:
            return self.step()  # which takes the same passes and fails with the reason
        self._fresh = False  # the state is back at level n, or has drifted
        if why == launch.EXCLUDED_PARTICLES:
            return self._after_drift(done["dt"], excluded=True)
        if why == launch.OVERFLOW:
            return self._overflowed(done["overflow"])
        return self._not_converged("density" if why == launch.DENSITY_FAILED else "divergence")

    def _count(self, done: dict) -> None:
        """Take in a launch's steps, time, sorts and solve figures."""
        self.steps += done["steps"]
        self.sorts += done["sorts"]
        self.t = done["t"]
        if done["steps"]:
            self.dt = done["dt_done"]
        self.cap_hits += done["cap_hits"]
        for k, name in enumerate(SOLVES):
            ran, total, most = (int(v) for v in done["iterations"][k])
            if ran:
                self._tally(name, ran, total, most, float(done["error"][k]))

    def _tally(self, name: str, solves: int, iterations: int, most: int, error: float) -> None:
        """Count `solves` solves of `name` taking `iterations` in all, `most` in one, the last
        ending at mean error `error`."""
        counts = self.iterations[name]
        counts[0], counts[1], counts[2] = counts[0] + solves, counts[1] + iterations, max(counts[2], most)
        self.last_error[name] = error

    # -- measuring ----------------------------------------------------------
    def measure(self) -> list[float]:
        """Probe values at the current time; the pressure is that of the last step's two solves."""
        if not self._fresh:
            self._refresh()
        self.passes.pressure(self.particles.state.q, self.particles.state.q_v)
        return self.probes.measure(self.models, self.tank_x())

    def density_error(self) -> float:
        """max (rho - rho0) / rho0 of the fluid now: the compression the solve left."""
        if not self._fresh:
            self._refresh()
        return float(self.passes.max_compression())

    def _scheme_methods(self) -> list[tuple[object, str, str]]:
        """The list with the density, the non-pressure passes, the two solves."""
        return ([(self.passes, "neighbours", "neighbour_search")]
                + [(self.passes, name, "forces") for name in ("stress", "non_pressure", "accelerate")]
                + [(self.solver, name, "pressure_solve") for name in
                   ("begin", "iterate", "release", "rescore", "solve", "finish")]
                + [(self, "flow_time_step", "time_step")])

    def summary_figures(self) -> dict:
        return {"dfsph": self.figures()}

    def figures(self) -> dict:
        """The solves' iterations a step (mean, max), and the last mean errors, for summary.json."""
        out = {}
        for name, (steps, total, most) in self.iterations.items():
            out[f"{name}_iterations_mean"] = total / steps if steps else 0.0
            out[f"{name}_iterations_max"] = most
        out["density_error_mean"] = self.last_error["density"]
        out["divergence_error_mean"] = self.last_error["divergence"]
        out["iteration_cap_hits"] = self.cap_hits
        return out

    def _scheme_bytes(self) -> int:
        from ..particles import field_bytes

        return sum(field_bytes(f) for f in self.passes.fields() + self.solver.fields())
