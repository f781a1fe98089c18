"""Write docs/parameters.md from the dataclasses of auvlab.settings.scenario (run from the repo
top).

    python docs/scripts/gen_parameters.py

Each field's default comes from the dataclass; unit and source from the comment beside
it in params.py (the comment is the single source of truth), with the class docstring's
first line as the section's description.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from pathlib import Path

from auvlab.settings import scenario as params
from auvlab.settings.planner import PlannerSettings

SECTIONS = [
    ("vehicle", params.Remus100, "Prestero (2001) thesis values as transcribed in public "
     "simulators unless the comment says otherwise"),
    ("plant", params.PlantSettings, "auvlab choice (the paper does not say what it simulated)"),
    ("initial", params.InitialState, "paper Sec. 5.2 pose; velocities auvlab choice"),
    ("gains", params.ControllerGains, "paper Sec. 5.2"),
    ("guidance.mpc", params.MPCSettings, "paper Sec. 4.2 and 5.2"),
    ("guidance.los", params.LOSSettings, "paper Sec. 5.2 (LOS-1 = 5 m, LOS-2 = 15 m)"),
    ("guidance", params.GuidanceSettings, "auvlab"),
    ("waves", params.WaveSettings, "height: paper Sec. 5.3; the rest auvlab choice"),
    ("path", params.PathSettings, "auvlab fixed path near the paper's path 1"),
    ("run", params.RunSettings, "T: paper Sec. 5.2; the rest auvlab choice"),
    ("planner (auvlab plan)", PlannerSettings, "paper Sec. 5.1 unless the comment says "
     "otherwise"),
]


def _comments(cls: type) -> dict[str, str]:
    src = inspect.getsource(cls)
    out: dict[str, str] = {}
    pending: list[str] = []
    for line in src.splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            pending.append(stripped.lstrip("# ").strip())
            continue
        m = re.match(r"\s+([A-Za-z_][A-Za-z_0-9]*)\s*:\s*[^=]+=.*?(#\s*(.*))?$", line)
        if m and not stripped.startswith(("def ", "return", "@")):
            comment = (m.group(3) or "").strip()
            if pending and not comment:
                comment = " ".join(pending)
            out[m.group(1)] = comment
        pending = []
    return out


# Fields whose line in params.py carries no comment: meaning and source written here.
NOTES = {
    "PlantSettings.model": "'coupled' (Prestero 5-DOF, default) or 'nominal' (eq. 18, d = 0); "
                           "auvlab choice",
    "PlantSettings.hydro_scale": "factor on the plant's damping, lift and fin coefficients; "
                                 "auvlab (model-uncertainty studies)",
    "InitialState.sway": "m/s, v_r(0); auvlab choice", "InitialState.heave": "m/s, w_r(0)",
    "InitialState.pitch_rate": "rad/s, q(0)", "InitialState.yaw_rate": "rad/s, r(0)",
    "MPCSettings.Nc": "control horizon N_c, paper 5.2", "MPCSettings.Np": "prediction "
    "horizon N_p, paper 5.2", "MPCSettings.Q_max": "(42), paper 5.2",
    "MPCSettings.Q_min": "(42), paper 5.2", "MPCSettings.Q33": "theta_e weight, paper 5.2",
    "MPCSettings.Q44": "psi_e weight, paper 5.2", "MPCSettings.R11": "theta_ed weight, paper",
    "MPCSettings.R22": "psi_ed weight, paper", "MPCSettings.hold_last_move": "hold the last "
    "move after N_c instead of zero (not the paper's (35)); auvlab option",
    "MPCSettings.backend": "'fast' exact active-set box QP or 'cvxpy'; auvlab",
    "LOSSettings.theta_ed_max": "rad, command limit as (36)",
    "LOSSettings.psi_ed_max": "rad, command limit as (36)",
    "GuidanceSettings.law": "'mpc' or 'los'", "GuidanceSettings.mpc": "MPC settings",
    "GuidanceSettings.los": "LOS settings",
    "WaveSettings.kind": "'none', 'regular' or 'irregular'; paper: a 1 m wave",
    "WaveSettings.spectrum": "'pierson-moskowitz' or 'jonswap' (irregular only)",
    "WaveSettings.components": "number of sinusoids (irregular only)",
    "WaveSettings.seed": "random phases (irregular only)",
    "PathSettings.waypoints": "(xi, eta, zeta) in m; DEFAULT_WAYPOINTS in params.py",
    "RunSettings.substeps": "RK4 steps per guidance period (dt = 0.01 s); auvlab",
    "RunSettings.stop_at_path_end": "end the run when the virtual target reaches the end",
}


def _docstring_attributes(cls: type) -> dict[str, str]:
    """Google-style ``Attributes:`` entries ("name [sym]: text", "a, b: text")."""
    doc = inspect.getdoc(cls) or ""
    parts = re.split(r"Attributes[^:\n]*:", doc, maxsplit=1)
    if len(parts) < 2:
        return {}
    out: dict[str, str] = {}
    last: list[str] = []
    for line in parts[1].splitlines():
        m = re.match(r"\s{4}([A-Za-z_0-9, ]+?)(\s*\[[^\]]*\])?:\s*(.*)$", line)
        if m:
            last = [n.strip() for n in m.group(1).split(",")]
            text = ((m.group(2) or "").strip() + " " + m.group(3)).strip()
            for n in last:
                out[n] = text
        elif line.startswith("        ") and last:
            for n in last:
                out[n] += " " + line.strip()
    return out


def _fmt(v: object) -> str:
    if isinstance(v, float):
        if math.isinf(v):
            return "inf"
        for name, k in (("pi/4", math.pi / 4), ("pi/2", math.pi / 2), ("-pi/2", -math.pi / 2)):
            if math.isclose(v, k):
                return f"{v:.6g} ({name})"
        if v != 0 and math.isclose(v / params.DEG, round(v / params.DEG)) and abs(v) < 7:
            return f"{v:.6g} ({round(v / params.DEG)} deg)"
        return f"{v:.6g}"
    if dataclasses.is_dataclass(v):
        return f"see `{type(v).__name__}`"
    if isinstance(v, tuple) and len(v) > 4:
        return f"{len(v)} values"
    return f"`{v!r}`".replace("|", "\\|")


def main() -> None:
    lines = [
        "# Parameters",
        "",
        "Every number of `auvlab.settings.scenario` (and the planner's `PlannerSettings`),",
        "with its",
        "default, unit and source. Generated from the dataclasses by",
        "`python docs/scripts/gen_parameters.py`; the unit/source column is the comment",
        "beside the field in the code. TOML tables take the section names below",
        "(`[guidance.mpc]`, `[waves]`, ...).",
        "",
    ]
    for section, cls, source in SECTIONS:
        doc = (inspect.getdoc(cls) or "").split("\n\n")[0].replace("\n", " ")
        lines += [f"## `{section}` — `{cls.__name__}`", "", doc, "",
                  f"Source unless noted: {source}.", "",
                  "| field | default | unit, source, note |", "|---|---|---|"]
        notes = _comments(cls)
        attrs = _docstring_attributes(cls)
        inst = cls()
        for f in dataclasses.fields(cls):
            note = (notes.get(f.name) or attrs.get(f.name)
                    or NOTES.get(f"{cls.__name__}.{f.name}", "")).replace("|", "\\|")
            lines.append(f"| `{f.name}` | {_fmt(getattr(inst, f.name))} | {note} |")
        lines.append("")
    Path("docs/parameters.md").write_text("\n".join(lines), encoding="utf-8")


if __name__ == "__main__":
    main()
