"""Guidance laws: the commanded pitch and yaw of the vehicle (``mpc``: LTV-MPC, eqs 31-43,
with its box QP in ``qp``; ``los``: line-of-sight; ``command``: their common interface)."""
