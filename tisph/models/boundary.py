"""Dynamic boundary particles (Crespo et al. 2007; DualSPHysics' DBC), SPEC section 3.

Walls and the baffle are layers of particles that move with the tank (x = x_ref + S(t),
v = dS/dt, `tisph.integrators`) and integrate only their density, from the continuity sum
over their fluid neighbours; their pressure then follows from the equation of state and
pushes the fluid back.  They carry no turbulence stress and take no part in density
diffusion.  A fluid-wall pair's viscosity (alpha or nu) is scaled by DualSPHysics'
ViscoBoundFactor (`physics.visco_bound_factor`).
"""
import taichi as ti


@ti.func
def wall_factor(both_fluid, visco_bound_factor):
    """The factor on a pair's viscosity: 1 between fluid particles, ViscoBoundFactor with a wall."""
    return 1.0 if both_fluid else visco_bound_factor
