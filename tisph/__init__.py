"""tisph: weakly compressible SPH for liquid sloshing in moving tanks, on Taichi."""
import sys

if sys.version_info < (3, 11):  # tisph.config reads scenes with tomllib (3.11)
    raise ImportError("tisph needs Python 3.11 or newer (tomllib); this is %d.%d" % sys.version_info[:2])

__version__ = "0.1.0"
