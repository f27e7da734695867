"""report.json and report.md of an Identification.

report.json's schema (format REPORT_FORMAT; every number SI, units in the names):

    {"syntrack_identify": 1,
     "sources": [LOG, ...], "prior_source": str, "held_out": str (what was predicted),
     "uncertainty": {"method": "block bootstrap over time", "draws": int, "block_s": float,
                     "note": str},
     "fields": {"controller.model.FIELD": {"value": float, "std": float | null,
                "identified": bool, "prior": float}, ...}   # every [controller.model] field
                # of identified.toml: fields.ROBOT_FIELDS, then the wheel friction's
                # (viscous_Nm_s_rad, coulomb_Nm, per wheel) where --friction fitted them
     "combinations": {NAME: {"value", "std", "prior", "output_error"}, ...}
         # R_M_v_kgm, R_mcd_v_kgm2, R_over_l_M_omega_kgm, R_over_l_mcd_kg
     "environment": {"d1_mean_N": {"value", "std"}, "d2_mean_Nm": {...}},  # not the robot
     "friction": {NAME: {"value", "std"}, ...},       # empty without --friction; each
         # channel's (viscous_v_Nm_s_rad, ...) and their combination (viscous_Nm_s_rad, ...)
     "samples": {"fitted_intervals", "checked_for_skids", "rejected_as_skids",
                 "fraction_rejected", "skid_threshold_m_s", "bootstrap_blocks"},
     "excitation": {"omega_p95_rad_s", "v_omega_p95_m_s2", "tau_v_range_Nm",
                    "tau_omega_range_Nm"},
     "prediction": {"0.5s" | "2s": {"prior" | "identified" | "identified_without_environment":
                    {"v_rms_m_s", "omega_rms_rad_s", "windows"}}},
         # prior, identified: that robot under the identified environment's mean disturbances
         # (the same for both: the comparison is of the robots); the last, without them
     "settings": {"window_s", "friction", "instruments", "skid_threshold_m_s"}}

A field's "std" is its bootstrap standard deviation (null where it is fixed at the prior:
"identified" false). `tune --vary-from` reads "fields".
"""

from __future__ import annotations

from syntrack.identify.dynamics import COMBINATIONS, ENVIRONMENT, estimate_of_robot
from syntrack.identify.fields import FRICTION_CHANNELS, FROM_DYNAMICS, FROM_ROLLING, ROBOT_FIELDS
from syntrack.identify.pipeline import Identification

REPORT_FORMAT = 1
UNCERTAINTY_NOTE = ("the standard deviation of each estimate over refits on the logs' "
                    "blocks of time drawn with replacement: it holds the noise and its "
                    "correlation in time, not a bias that every block shares (where eq. 9 and "
                    "the robot differ); compare the output-error values and the held-out "
                    "predictions for that")


def _pair(result: Identification, name: str) -> dict:
    return {"value": result.estimates[name], "std": result.stds.get(name)}


def report_data(result: Identification) -> dict:
    """report.json's content (the module docstring's schema)."""
    identified = set(FROM_DYNAMICS) | (set(FROM_ROLLING) if result.rolling_identified else set())
    fields = {}
    for name in ROBOT_FIELDS:
        flag = name in identified
        fields[f"controller.model.{name}"] = {
            "value": getattr(result.robot, name),
            "std": result.stds.get(name) if flag else None,
            "identified": flag, "prior": getattr(result.prior, name)}
    for name in FRICTION_CHANNELS:
        if name in result.estimates:
            fields[f"controller.model.{name}"] = {
                "value": getattr(result.robot, name), "std": result.stds[name],
                "identified": True, "prior": getattr(result.prior, name)}
    prior = estimate_of_robot(result.prior).combinations()
    combinations = {name: {**_pair(result, name), "prior": prior[name],
                           "output_error": None if result.output_error is None
                           else float(result.output_error[name])}
                    for name in COMBINATIONS}
    friction = {k: _pair(result, k) for k in result.estimates
                if k.startswith(("viscous", "coulomb"))}
    o = result.options
    return {
        "syntrack_identify": REPORT_FORMAT, "sources": result.sources,
        "prior_source": result.prior_source, "held_out": result.held_out,
        "uncertainty": {"method": "block bootstrap over time", "draws": o.draws,
                        "block_s": o.block_s, "note": UNCERTAINTY_NOTE},
        "fields": fields, "combinations": combinations,
        "environment": {k: _pair(result, k) for k in ENVIRONMENT},
        "friction": friction, "samples": result.samples, "excitation": result.excitation,
        "prediction": result.predictions,
        "settings": {"window_s": o.window_s, "friction": o.friction,
                     "instruments": o.instruments, "skid_threshold_m_s": o.skid_threshold_m_s},
    }


def _num(value, digits: int = 5) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def report_markdown(data: dict) -> str:
    """report.md: the same facts as report.json, as tables."""
    lines = ["# Identified robot", "", f"From {', '.join(data['sources'])}; prior: "
             f"{data['prior_source']}.", "",
             f"Uncertainty (±): {data['uncertainty']['method']}, "
             f"{data['uncertainty']['draws']} draws of {data['uncertainty']['block_s']:g} s "
             f"blocks: {data['uncertainty']['note']}.", "",
             "## The combinations eq. 9 determines", "",
             "| combination | identified | ± | prior | output error (cross-check) |",
             "|---|---|---|---|---|"]
    for name, c in data["combinations"].items():
        lines.append(f"| {name} | {_num(c['value'])} | {_num(c['std'], 2)} | "
                     f"{_num(c['prior'])} | {_num(c['output_error'])} |")
    lines += ["", "R_mcd_v_kgm2 (the v channel's m_c d) is a check: identified.toml takes m_c d "
              "from the omega channel.", "", "## Fields (identified.toml)", "",
              "| field | value | ± | prior | |", "|---|---|---|---|---|"]
    for name, f in data["fields"].items():
        lines.append(f"| {name} | {_num(f['value'])} | {_num(f['std'], 2)} | {_num(f['prior'])}"
                     f" | {'identified' if f['identified'] else 'fixed at the prior'} |")
    lines += ["", "## The environment (not the robot; not in identified.toml)", "",
              "| mean disturbance | value | ± |", "|---|---|---|"]
    for name, e in data["environment"].items():
        lines.append(f"| {name} | {_num(e['value'])} | {_num(e['std'], 2)} |")
    if data["friction"]:
        lines += ["", "## Wheel friction (per wheel, from each channel)", "",
                  "| term | value | ± |", "|---|---|---|"]
        lines += [f"| {k} | {_num(f['value'])} | {_num(f['std'], 2)} |"
                  for k, f in data["friction"].items()]
    s = data["samples"]
    lines += ["", "## Samples", "", f"{s['fitted_intervals']} intervals fitted; "
              f"{s['rejected_as_skids']} of {s['checked_for_skids']} samples rejected as skids "
              f"({100 * s['fraction_rejected']:.2f} %, rim-speed residual above "
              f"{_num(s['skid_threshold_m_s'], 3)} m/s); {s['bootstrap_blocks']} bootstrap "
              "blocks.", "", "## Open-loop prediction on held-out data", "",
              f"Predicted: {data['held_out']}.", "",
              "| horizon | model | v RMS [m/s] | omega RMS [rad/s] | windows |",
              "|---|---|---|---|---|"]
    for horizon, models in data["prediction"].items():
        for model, e in models.items():
            lines.append(f"| {horizon} | {model} | {_num(e['v_rms_m_s'], 3)} | "
                         f"{_num(e['omega_rms_rad_s'], 3)} | {e['windows']} |")
    return "\n".join(lines) + "\n"
