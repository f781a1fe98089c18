"""Path planning, Sec. 2 of the paper: natural cubic spline (1)-(8) in ``spline``, seabed (58)
in ``seabed``, fitness (14) in ``fitness``, encoding (12)-(13) in ``encoding``, PSO / IPSO
(9)-(11) in ``pso``, settings in ``settings`` and the entry point
``planner.plan_path(PlannerSettings(), seed)``. See docs/planning.md.
"""
