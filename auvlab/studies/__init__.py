"""Studies: the paper's experiments (``experiments``, ``reproduce``), the PSO / IPSO
comparison (``planner_comparison``) and parameter sweeps (``sweep``)."""
