"""tisph: weakly compressible SPH for liquid sloshing in moving tanks, on Taichi."""
__version__ = "0.1.0"
