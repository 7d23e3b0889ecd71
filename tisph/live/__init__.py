"""The live sandbox: a controller that applies changes to a running solver, and its window."""
