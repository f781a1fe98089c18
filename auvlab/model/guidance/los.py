"""Line-of-sight guidance in the Serret-Frenet frame, the law the paper compares with.

With lookahead distance Delta the vehicle aims at a point Delta ahead of the target on
the path tangent, which in {SF} gives the desired approach angles

    psi_ed   = -atan(y_e / Delta)     (turn back toward the path when y_e > 0)
    theta_ed =  atan(z_e / Delta)     (pitch up when deeper than the path, z_e > 0)

clipped to the same bounds (36) as the MPC. It returns a GuidanceCommand like
[`auvlab.model.guidance.mpc.MPCGuidance`][auvlab.model.guidance.mpc.MPCGuidance], so it
plugs in where the MPC does. The paper's LOS-1 and LOS-2 use Delta = 5 m and 15 m.
"""

from __future__ import annotations

import math
import time

from auvlab.model.guidance.command import GuidanceCommand
from auvlab.settings.scenario import LOSSettings


class LOSGuidance:
    """Stateless LOS law with the [`MPCGuidance`][auvlab.model.guidance.mpc.MPCGuidance]
    interface."""

    def __init__(self, settings: LOSSettings) -> None:
        self.settings = settings
        self.failures = 0

    def reset(self) -> None:
        """Nothing to forget; present for interface parity with MPCGuidance."""

    def command(self, y_e: float, z_e: float, theta_e: float, psi_e: float) -> GuidanceCommand:
        start = time.perf_counter()
        s = self.settings
        psi_ed = -math.atan(y_e / s.lookahead)
        theta_ed = math.atan(z_e / s.lookahead)
        psi_ed = min(max(psi_ed, -s.psi_ed_max), s.psi_ed_max)
        theta_ed = min(max(theta_ed, -s.theta_ed_max), s.theta_ed_max)
        k_theta, k_psi = GuidanceCommand.stability_values(y_e, z_e, theta_ed, psi_ed)
        return GuidanceCommand(theta_ed, psi_ed, k_theta, k_psi,
                               solve_time=time.perf_counter() - start, status="los")
