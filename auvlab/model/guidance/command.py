"""What a guidance law hands to the dynamic controllers every sample T."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from auvlab.model.control.sliding import sign


@dataclass(frozen=True)
class GuidanceCommand:
    """Desired approach angles and the bookkeeping of the step that produced them.

    Attributes:
        theta_ed: desired pitch error angle (rad), the first move of U for the MPC.
        psi_ed: desired yaw error angle (rad).
        k_theta: stability-condition value -sgn(z_e) theta_ed of (39)-(40) (<= 0 wanted).
        k_psi: stability-condition value sgn(y_e) psi_ed (<= 0 wanted).
        solve_time: wall time of this step in seconds (building + solving the QP for MPC).
        status: "optimal", "los", or "failed" (the previous command was held).
        iterations: active-set iterations (0 where not applicable).
    """

    theta_ed: float
    psi_ed: float
    k_theta: float
    k_psi: float
    solve_time: float = 0.0
    status: str = "optimal"
    iterations: int = 0

    @staticmethod
    def stability_values(y_e: float, z_e: float, theta_ed: float, psi_ed: float,
                         ) -> tuple[float, float]:
        """(k_theta, k_psi) of eq. (39)."""
        return -sign(z_e) * theta_ed, sign(y_e) * psi_ed

    def is_finite(self) -> bool:
        return math.isfinite(self.theta_ed) and math.isfinite(self.psi_ed)


class GuidanceLaw(Protocol):
    """What the simulator needs of a guidance law (MPC, LOS, or one of your own)."""

    failures: int

    def command(self, y_e: float, z_e: float, theta_e: float, psi_e: float,
                ) -> GuidanceCommand: ...

    def reset(self) -> None: ...
