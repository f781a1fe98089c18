"""The model: what the paper simulates, one module per stage of its cascade (Fig. 1).

``path`` (natural cubic spline, eqs 1-8, and ``PathPoint``), ``vehicle`` (REMUS 100 5-DOF,
15-18), ``waves`` (first-order wave disturbances), ``frenet`` (Serret-Frenet errors, 20-25),
``virtual_target`` (the target and its disturbance observer, 26-30), ``guidance`` (LTV-MPC,
31-43, and LOS), ``control`` (the adaptive dynamical sliding-mode laws, 44-55), ``loop``
(the closed loop integrated by RK4: the readable reference of the compiled engine) and
``envelope`` (the physical envelope a run must stay in, and the text of a divergence).
"""
