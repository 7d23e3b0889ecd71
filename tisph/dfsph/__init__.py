"""Divergence-free SPH (Bender & Koschier 2015, 2017), `time.scheme = "dfsph"`: the solver
(`solver.py`), its neighbour passes (`passes.py`) and its two pressure solves (`solve.py`)."""
