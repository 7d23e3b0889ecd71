"""Analysis of a run, apart from the solver: nothing here needs Taichi.

- `linear_sloshing`: the linear modal theory of sloshing in a rectangular tank under
  horizontal forcing (Faltinsen & Timokha 2009, ch. 5), a reference for small motions;
- `scoring`: error figures (RMS, peak, KS, ...) of a run's probe series against a
  reference series (the linear solution, a CSV file, or another run);
- `convergence`: a dp ladder's errors against its finest run and the observed order;
- `plots`: matplotlib charts of speed against accuracy and of probe series.

Import the submodules themselves; this package imports none of them, so importing it
loads neither Taichi nor matplotlib.
"""
