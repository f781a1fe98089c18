"""Path planning, Sec. 2 of the paper: fitness (14) in ``fitness``, encoding (12)-(13) in
``encoding``, PSO / IPSO (9)-(11) in ``pso`` and the entry point
``planner.plan_path(PlannerSettings(), seed)``. The spline (1)-(8) it plans is
``auvlab.model.path``; its settings, the seabed (58) included, are in ``auvlab.settings``.
See docs/planning.md.
"""
