"""The command line, `tisph <command>` (`main`; the package layout is in `tisph.cli.main`):

- options: exit codes, the one-line-error parser, --set/--t-end/--dp, --arch/--precision;
- run: `tisph run` and `tisph run --resume`;
- info: `tisph keys`, `tisph inspect`;
- bench, sweep: `tisph bench`, `tisph sweep` (the work itself is tisph.bench, tisph.sweep);
- pictures: `run --render`'s options, `tisph compare`, `tisph doctor`;
- live: `tisph live`.
"""
from .main import main

__all__ = ["main"]
