"""Time stepping: the integrators' stages, the rules between them, and the fused launch.

    integrators.py  Symplectic and Verlet stages per particle, boundary motion, exclusions
    rules.py        the CFL time step and "the cells still hold", shared by Python and kernels
    stepper.py      several Symplectic steps in one CPU launch (`Solver.advance`)

One Symplectic step (`Solver.step`, and each step of a `Stepper` launch) runs

    forces at level n -> dt (rules.cfl_time_step) -> predictor -> forces at n + 1/2 -> corrector

with a neighbour sort before an evaluation only where the cells of the last one no
longer hold (rules.cells_hold).
"""
