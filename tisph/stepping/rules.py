"""The rules of a step: those Python (`Solver.step`, `DfsphSolver.step`) and the fused launches
(`stepping.stepper.Stepper`, `dfsph.launch.SerialSteps`) both apply, DFSPH's time step from the
flow, and the tank's motion as those launches compute it.

Each rule is a `ti.pyfunc`: the same source runs in Python on Python floats and inside a
kernel in f64, so the rule is written once and both paths round alike (the square root is
correctly rounded in both; min is written as Python's builtin min, so a NaN falls out the
same way).  `tank_motion` is the kernel's side of `motion.Sinusoid` (a `ti.func`).
"""
import taichi as ti


@ti.pyfunc
def cfl_time_step(cfl, h, acc_max, dt_cv_min, dt_viscous):
    """dt = CFL min(sqrt(h / max |F|), min_a h / (c_a + max_b |mu_ab|)) (Monaghan & Kos 1999),
    at most the viscous limit `dt_viscous` (`models.viscosity.time_step_limit`).

    `dt_cv_min` is the force pass' reduction of h / (c + max |mu|); without a force
    (max |F| = 0) the force term sets no limit."""
    dt = cfl * dt_cv_min
    if acc_max > 0.0:
        dt_f = ti.sqrt(h / acc_max)
        dt = cfl * (dt_cv_min if dt_cv_min < dt_f else dt_f)
    return dt_viscous if dt_viscous < dt else dt


@ti.pyfunc
def cells_hold(drift, shift, sorted_at, skin):
    """Whether every pair within 2h still lies in neighbouring cells of the last sort.

    Since that sort a fluid particle has moved at most `drift` and a wall particle exactly
    |S - S_sort| (the tank at `shift` now, at `sorted_at` then), so the separation of a pair
    has changed by at most twice the larger: that must fit in the `skin` by which the cells
    are wider than 2h."""
    moved = ti.abs(shift - sorted_at)
    return 2.0 * (moved if drift < moved else drift) <= skin


@ti.pyfunc
def flow_time_step(cfl, dp, v_max, acc_max, dt_max):
    """DFSPH's time step, set by the flow, not the sound speed (Bender & Koschier 2017, sec. 5):
    dt = min(cfl dp / max |v|, sqrt(cfl dp / max |a|)): no particle moves more than cfl dp in a
    step at its speed, nor more than half that from rest under its acceleration; at most `dt_max`
    (which also holds the viscous limit and the forcing's period)."""
    dt = dt_max
    if v_max * dt > cfl * dp:
        dt = cfl * dp / v_max
    if acc_max * dt * dt > cfl * dp:
        dt = ti.sqrt(cfl * dp / acc_max)
    return dt


@ti.func
def tank_motion(t, moving, amplitude, omega, phase):
    """S(t) and dS/dt of a motion's `launch_form`, A cos(omega t + phase), in f64 as
    `motion.Sinusoid` computes them in Python, to the bit (its phase is 0, and adding it changes
    no bit), and `live.motion.AdjustableSinusoid` too, but for the last bit where the compiler
    fuses the multiply-add (no motion: 0); checked against `step()` by tests/test_stepper.py and
    tests/test_dfsph_launch.py."""
    s: ti.f64 = 0.0
    v: ti.f64 = 0.0
    if moving:
        s = amplitude * ti.cos(omega * t + phase)
        v = -amplitude * omega * ti.sin(omega * t + phase)
    return s, v
