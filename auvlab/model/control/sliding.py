"""The two sliding-mode primitives shared by the virtual target, the MPC bound and the
ADSMC laws."""

from __future__ import annotations

import math


def sign(x: float) -> float:
    """sgn with sgn(0) = 0, as in the stability condition (40)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def switching_gain(s: float, k2: float, k3: float) -> float:
    """eps = k2 (1 - exp(-k3 |s|)), the adaptive switching gain of (29), (46), (51), (55)."""
    return k2 * (1.0 - math.exp(-k3 * abs(s)))
