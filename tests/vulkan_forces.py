"""Child process of tests/test_vulkan.py: the force pass on Vulkan against the NumPy transcription.

    python tests/vulkan_forces.py VARIANT [VARIANT ...]

Taichi runs one arch a process, and the test session's is the CPU, so this runs apart.
Prints one JSON line: the largest error of acc and drho relative to the reference's
largest value, per variant.
"""
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import SMALL_TANK, merge  # noqa: E402 (it starts Taichi on the CPU: the Solver below moves it)
from test_forces import MORE_VARIANTS, SHAKEN, VARIANTS, reference_rates  # noqa: E402
from tisph.config import settings_from_dict  # noqa: E402
from tisph.scene import FLUID  # noqa: E402
from tisph.solver import Solver  # noqa: E402


def main(variants):
    shaken = settings_from_dict(merge(SMALL_TANK, SHAKEN))
    solver = Solver(shaken, arch="vulkan")
    for _ in range(300):
        assert solver.step(), solver.reason
    state = solver.save_state()
    out = {}
    for name in variants:
        s = settings_from_dict(merge(merge(SMALL_TANK, SHAKEN), {**VARIANTS, **MORE_VARIANTS}[name]))
        solver = Solver(s, arch="vulkan")
        solver.load_state(state)
        solver.measure()  # sort and evaluate at that state: the gather pass
        d = solver.particles.state.to_numpy()
        order = np.argsort(d["pid"])
        x, v, rho, kind = (d[k][order] for k in ("x", "v", "rho", "kind"))
        ref_acc, ref_drho = reference_rates(x, v, rho, kind, s, solver.initial.mass(s["physics.rho0"]))
        acc, drho = solver.particles.acc.to_numpy()[order], solver.particles.drho.to_numpy()[order]
        out[name] = {"acc": float(np.abs(acc - ref_acc).max() / np.abs(ref_acc).max()),
                     "drho": float(np.abs(drho - ref_drho).max() / np.abs(ref_drho).max()),
                     "moving": float(np.abs(v[kind == FLUID]).max())}
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
