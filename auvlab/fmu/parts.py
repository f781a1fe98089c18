"""The closed loop split into two co-simulation FMUs: the plant and the controller.

Both are built from the closed loop's C core ``closed_loop.c`` (its derivative is the plant
half ``plant_rates`` then the controller half ``control_rates``); the part's model API is
``closed_loop_parts.h``, selected by ``MODEL_PART_PLANT`` / ``MODEL_PART_CONTROLLER`` in
the generated ``model_vars.h``. No equation is written twice.

* **plant** ([`plant_spec()`][auvlab.fmu.parts.plant_spec]) -- the REMUS 100 kinematics and
  dynamics (15)-(18), coupled or nominal, in the waves. Inputs
  [`PLANT_INPUTS`][auvlab.fmu.parts.PLANT_INPUTS] (fin angles and thrust), outputs
  [`PLANT_OUTPUTS`][auvlab.fmu.parts.PLANT_OUTPUTS]: pose, relative velocities and the
  accelerations u_dot, v_dot, w_dot, q_dot, r_dot, which the ADSMC laws (44)-(55) consume.
  The accelerations depend directly on the inputs (direct feedthrough): after an input is
  set they are recomputed for it.
* **controller** ([`controller_spec()`][auvlab.fmu.parts.controller_spec]) -- virtual
  target (26)-(30), guidance (LTV-MPC (31)-(43) or LOS) fired at k T, ADSMC (44)-(55) with
  the actuator states. Inputs [`CONTROLLER_INPUTS`][auvlab.fmu.parts.CONTROLLER_INPUTS]
  (the measured state), outputs the actuator commands
  [`ACTUATORS`][auvlab.fmu.parts.ACTUATORS] (states: no direct feedthrough) and diagnostic
  signals.

Both parts take the closed loop's whole parameter set (same names, start values and
ranges), so one scenario's start values
([`auvlab.fmu.cosim.start_values`][auvlab.fmu.cosim.start_values]) configure both; each
part uses what it needs. The internal step of both is ``run.guidance_period / run.substeps`` (RK4).
"""

from __future__ import annotations

from auvlab.errors import MIN_WAYPOINT_GAP
from auvlab.fmu.closed_loop import closed_loop_variables, stop_time
from auvlab.fmu.spec import ModelSpec, Variable
from auvlab.results.trajectory import SIGNAL_INFO
from auvlab.settings.limits import MIN_FIN_MOMENT, MIN_WATER_DEPTH
from auvlab.settings.scenario import Scenario

PLANT_IDENTIFIER = "auvlab_plant"
CONTROLLER_IDENTIFIER = "auvlab_controller"

#: The actuator commands, in the order of the controller protocol's tuples.
ACTUATORS: tuple[str, ...] = ("delta_s", "delta_r", "X_tau")
#: Inputs of the plant FMU (= [`ACTUATORS`][auvlab.fmu.parts.ACTUATORS]).
PLANT_INPUTS: tuple[str, ...] = ACTUATORS
#: The plant's state (pose and relative velocities).
STATE: tuple[str, ...] = ("xi", "eta", "zeta", "theta", "psi", "u_r", "v_r", "w_r", "q", "r")
#: The accelerations the plant outputs (u_dot, q_dot, r_dot are what the laws measure).
ACCELERATIONS: tuple[str, ...] = ("u_dot", "v_dot", "w_dot", "q_dot", "r_dot")
#: Outputs of the plant FMU.
PLANT_OUTPUTS: tuple[str, ...] = STATE + ACCELERATIONS + ("u_w", "v_w", "w_w", "n_p")
#: Inputs of the controller FMU: the measured state the laws (44)-(55) use.
CONTROLLER_INPUTS: tuple[str, ...] = STATE + ("u_dot", "q_dot", "r_dot")
#: Outputs of the controller FMU (actuators first).
CONTROLLER_OUTPUTS: tuple[str, ...] = ACTUATORS + (
    "theta_ed", "psi_ed", "k_theta", "k_psi", "sigma", "u_F", "x_e", "y_e", "z_e",
    "theta_e", "psi_e", "xi_P", "eta_P", "zeta_P", "d_hat_x", "d_hat_u", "d_hat_q",
    "d_hat_r", "s1", "s2", "s3", "qp_status", "qp_iterations")

_ACC_INFO = {
    "u_dot": ("m/s2", "surge acceleration du_r/dt (16)"),
    "v_dot": ("m/s2", "sway acceleration dv_r/dt (16)"),
    "w_dot": ("m/s2", "heave acceleration dw_r/dt (16)"),
    "q_dot": ("rad/s2", "pitch acceleration dq/dt (16)"),
    "r_dot": ("rad/s2", "yaw acceleration dr/dt (16)"),
}


def _info(name: str) -> tuple[str | None, str]:
    if name in _ACC_INFO:
        return _ACC_INFO[name]
    sig = SIGNAL_INFO[name]
    return (sig.unit or None), sig.description


def _parameters(sc: Scenario) -> list[Variable]:
    return [v for v in closed_loop_variables(sc) if v.causality == "parameter"]


def _constants(part: str) -> tuple[tuple[str, float], ...]:
    base = (("MODEL_MIN_FIN_MOMENT", MIN_FIN_MOMENT),
            ("MODEL_MIN_WATER_DEPTH", MIN_WATER_DEPTH),
            ("MODEL_MIN_WAYPOINT_GAP", MIN_WAYPOINT_GAP))
    if part == "plant":
        return base + (("MODEL_PART_PLANT", 1.0), ("MODEL_FEEDTHROUGH", 1.0))
    return base + (("MODEL_PART_CONTROLLER", 1.0),)


def _part_spec(sc: Scenario, part: str, identifier: str, description: str,
               variables: list[Variable]) -> ModelSpec:
    """The ModelSpec of one part: the closed loop's core built with MODEL_PART_<part>,
    the default experiment of the scenario's duration with the internal step
    T / substeps."""
    return ModelSpec(
        model_identifier=identifier,
        description=description,
        core_sources=("closed_loop.c", "boxqp.c"),
        extra_headers=("boxqp.h", "envelope.h", "array_math.h", "closed_loop_parts.h"),
        variables=tuple(variables),
        start_time=0.0, stop_time=stop_time(sc),
        step_size=sc.run.guidance_period / sc.run.substeps,
        constants=_constants(part),
    )


def plant_spec(scenario: Scenario | None = None) -> ModelSpec:
    """The plant FMU for ``scenario`` (default scenario if None).

    Inputs ``delta_s``, ``delta_r`` (rad) and ``X_tau`` (N), start 0; outputs
    [`PLANT_OUTPUTS`][auvlab.fmu.parts.PLANT_OUTPUTS]. Default experiment: the scenario's
    duration with the internal step T / substeps.
    """
    sc = scenario if scenario is not None else Scenario()
    variables = _parameters(sc)
    for name in PLANT_INPUTS:
        unit, text = _info(name)
        variables.append(Variable(name, causality="input", variability="continuous",
                                  start=0.0, unit=unit, description=text + " (held)"))
    for name in PLANT_OUTPUTS:
        unit, text = _info(name)
        variables.append(Variable(name, unit=unit, description=text))
    return _part_spec(sc, "plant", PLANT_IDENTIFIER,
                      "REMUS 100 plant (15)-(18) in waves: fins and thrust in, pose, "
                      "velocities and accelerations out (auvlab, closed_loop.c core)",
                      variables)


def _initial_measurement(sc: Scenario) -> dict[str, float]:
    ini = sc.initial
    u0 = sc.run.u_rd if ini.surge is None else ini.surge
    return {"xi": ini.xi, "eta": ini.eta, "zeta": ini.zeta, "theta": ini.theta,
            "psi": ini.psi, "u_r": u0, "v_r": ini.sway, "w_r": ini.heave,
            "q": ini.pitch_rate, "r": ini.yaw_rate, "u_dot": 0.0, "q_dot": 0.0,
            "r_dot": 0.0}


def controller_spec(scenario: Scenario | None = None) -> ModelSpec:
    """The controller FMU for ``scenario`` (default scenario if None).

    Inputs [`CONTROLLER_INPUTS`][auvlab.fmu.parts.CONTROLLER_INPUTS] (start values: the
    scenario's initial state, accelerations 0), outputs
    [`CONTROLLER_OUTPUTS`][auvlab.fmu.parts.CONTROLLER_OUTPUTS], ``qp_failures`` and
    ``path_end``.
    """
    sc = scenario if scenario is not None else Scenario()
    variables = _parameters(sc)
    start = _initial_measurement(sc)
    for name in CONTROLLER_INPUTS:
        unit, text = _info(name)
        variables.append(Variable(name, causality="input", variability="continuous",
                                  start=float(start[name]), unit=unit,
                                  description="measured " + text + " (held)"))
    for name in CONTROLLER_OUTPUTS:
        unit, text = _info(name)
        variables.append(Variable(name, unit=unit, description=text))
    variables += [
        Variable("path_end", type="Boolean", variability="discrete",
                 description="the virtual target reached the end of the path"),
        Variable("qp_failures", type="Integer", variability="discrete",
                 description="guidance steps whose QP failed so far"),
    ]
    return _part_spec(sc, "controller", CONTROLLER_IDENTIFIER,
                      "Virtual target, LTV-MPC or LOS guidance and ADSMC: measured state "
                      "in, fins and thrust out (auvlab, closed_loop.c core)",
                      variables)
