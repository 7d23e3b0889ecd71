"""Whether a scene's particles fit in this machine's memory, estimated before anything is allocated."""
from __future__ import annotations

import os

# f64 fields, sort buffer included (summary.json reports the real figure): WCSPH, and DFSPH with
# its neighbour list (734-738 B measured at dp = 0.008 and 0.02, `Solver.bytes_per_particle`)
BYTES_PER_PARTICLE = {"wcsph": 260, "dfsph": 750}


def estimated_particles(s) -> int:
    """Fluid and wall particles of `s` (a `config.Settings`), from the lattice."""
    v = s.values
    dp, layers = s.dp, v["boundary.layers"]
    fluid = (s.fluid_x_max - v["fluid.x_min"]) * v["fluid.depth"] / dp ** 2
    perimeter = 2 * (v["tank.length"] + v["tank.height"]) + 8 * layers * dp
    return int(fluid + perimeter * layers / dp)


def physical_memory() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def memory_problem(s) -> str | None:
    """Why a dp is too small for the particles to fit in memory (or in a 32-bit index), or None."""
    n = estimated_particles(s)
    need = n * BYTES_PER_PARTICLE[s.values["time.scheme"]]
    have = physical_memory()
    if n >= 2 ** 31 - 1 or (have is not None and need > 0.8 * have):
        have_text = f"; this machine has {have / 2 ** 30:.1f} GiB" if have else ""
        return f"resolution.dp = {s.dp:g}: about {n:.3g} particles would need {need / 2 ** 30:.1f} GiB{have_text}"
    return None
