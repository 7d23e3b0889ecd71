"""Throughput of the solver on the thesis' variation 1, in particle-steps per second.

    python benchmarks/throughput.py [--dp 0.008 0.004] [--steps 200] [--arch cpu] [--precision f64] [--json FILE]

`tisph bench` with this script's defaults (tisph/bench.py has the method: compile
timed apart, a few steps to leave the start, the steps timed plain, then again with
a device sync around each phase). Figures are printed, never asserted: compare
ratios measured in one run on one machine.
"""
import argparse
import sys

from tisph.cli.bench import add_arguments, command
from tisph.config import ConfigError


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(p, dps=(0.008, 0.004), steps=200)
    try:
        return command(p.parse_args(argv))
    except ConfigError as e:
        print(f"throughput: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
