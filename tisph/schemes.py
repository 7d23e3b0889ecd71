"""The pressure schemes by name: `new_solver` builds the solver of a scene's `time.scheme`."""
from __future__ import annotations

from .config import Settings
from .dfsph.solver import DfsphSolver
from .models import Scheme
from .solver import Solver
from .solver_base import SolverBase

SOLVERS: dict[str, type[SolverBase]] = {Scheme.WCSPH: Solver, Scheme.DFSPH: DfsphSolver}


def new_solver(settings: Settings, arch: str = "cpu", precision: str = "f64", **options) -> SolverBase:
    """The solver of the scene's `time.scheme`, with `options` as its constructor takes them."""
    return SOLVERS[settings["time.scheme"]](settings, arch, precision, **options)
