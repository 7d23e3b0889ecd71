"""The vector width of the listed pair loop, read off Taichi's optimized LLVM IR.

    python benchmarks/listed_ir.py [--precision f64|f32]

Builds a small shaken tank with `print_kernel_llvm_ir_optimized`, takes steps until the
neighbour list is used, and counts the vector types and vector square roots in the listed
kernel's IR (Taichi writes each kernel's IR to a `taichi_kernel_cpu_llvm_ir_optimized_*.ll`
file in the working directory), with a digest of that IR: `<4 x double>` arithmetic in f64
on AVX2 is what makes the listed pass fast (docs/benchmarks.md).  Run it on two trees
(PYTHONPATH=OTHER_TREE) to check that a refactoring left the loop as it was.  Figures are
printed, never asserted.
"""
import argparse
import collections
import hashlib
import os
import re
import subprocess
import sys
import tempfile

CHILD = """
import sys
from tisph import backend
backend.init("cpu", sys.argv[1], print_kernel_llvm_ir_optimized=True, offline_cache=False)
from tisph.config import settings_from_dict
from tisph.solver import Solver
s = settings_from_dict({"tank": {"length": 0.6, "height": 0.4, "lid": False}, "fluid": {"depth": 0.25},
                        "resolution": {"dp": 0.005}, "motion": {"type": "sinusoid", "amplitude": 0.02, "period": 0.5}})
solver = Solver(s, parallel=True)
solver.step()
solver.interaction.evaluate(solver.models, listed=True)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--precision", default="f64", choices=("f64", "f32"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-c", CHILD, args.precision], stdout=subprocess.DEVNULL, check=True,
                       cwd=tmp)
        texts = [open(os.path.join(tmp, f)).read() for f in sorted(os.listdir(tmp)) if f.endswith(".ll")]
    counts = collections.Counter()
    digest = hashlib.sha256()
    for block in texts:  # one kernel each; keep the listed pass'
        if not re.search(r"(?m)^define .*evaluate_listed", block):
            continue
        counts["kernels"] += 1
        # the IR itself, less the names that carry a compile counter
        block = re.sub(r"evaluate_listed[A-Za-z0-9_]*", "", block)
        digest.update(re.sub(r"(%struct\.[A-Za-z_]+)\.\d+", r"\1", block).encode())
        for pattern in (r"<4 x double>", r"<8 x float>", r"<4 x float>", r"llvm\.masked\.gather", r"llvm\.sqrt\.v\d+f\d+"):
            counts[pattern] += len(re.findall(pattern, block))
    print(f"precision {args.precision}: the listed kernel's IR")
    for pattern, n in sorted(counts.items()):
        print(f"  {pattern:24s} {n}")
    print(f"  IR digest (names stripped): {digest.hexdigest()[:16]}")


if __name__ == "__main__":
    main()
