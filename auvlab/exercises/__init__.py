"""Exercises of the lessons: checkers that say right or wrong with a hint.

>>> from auvlab.exercises import check_poles
>>> check_poles([[0.5, 0.0], [0.0, 0.9]], [0.9, 0.5])
[RIGHT] all 2 poles match the eigenvalues of A.

Reference solutions are in [`auvlab.exercises.solutions`][auvlab.exercises.solutions]
(kept out of the lessons).
"""

from auvlab.exercises.checks import (
    CheckResult,
    check_feedback_poles,
    check_lyapunov_matrix,
    check_model_matrices,
    check_pole_placement_gain,
    check_poles,
    check_prediction_matrices,
    check_qp_solution,
    check_surge_loop_poles,
    check_switching_gain,
    pitch_loop_jacobian,
    surge_loop_jacobian,
)

__all__ = [
    "CheckResult",
    "check_feedback_poles",
    "check_lyapunov_matrix",
    "check_model_matrices",
    "check_pole_placement_gain",
    "check_poles",
    "check_prediction_matrices",
    "check_qp_solution",
    "check_surge_loop_poles",
    "check_switching_gain",
    "pitch_loop_jacobian",
    "surge_loop_jacobian",
]
