"""The bridge report as text: the terminal summary and the plot's side panel (deflections in mm, times in s)."""

from __future__ import annotations

import math
import textwrap

from weaver_sandbox.studies.bridge.response import SIGNALS

#: Rows of the figures table: (report key, format) for analytic, the three signals and the model.
_STEP_ROWS = (("steady_m", "mm"), ("overshoot_pct", "pct"), ("peak_time_s", "sec"), ("settling_time_s", "sec"))
#: Rows with the signals only: (report key, format).
_ERROR_ROWS = (("rms_error_vs_analytic_m", "mm"), ("rms_error_vs_analytic_pct", "pct1"), ("rms_error_vs_model_m", "mm"))


def _formats(width: int) -> dict:
    """Number formats of one table: width 0 for the summary's free width, 6 for the panel's columns."""
    w = str(width) if width else ""
    return {
        "mm": lambda v: f"{1e3 * v:{w}.3f}",
        "pct": lambda v: f"{v:{w}.2f}",
        "pct1": lambda v: f"{v:{w}.1f}",
        "sec": lambda v: (" " * (width - 3) + "inf") if not math.isfinite(v) else f"{v:{w}.3f}",
    }


def _table(report: dict, width: int) -> list[list[str]]:
    """The formatted cells of each row: analytic, signals and model for a step row; signals only for an error row."""
    a, s = report["analytic"], report["sim"]
    mo = report["model"]["variants"]["full"]["commanded"]
    fmt = _formats(width)
    rows = [[fmt[f](a[k]), *(fmt[f](s[sig][k]) for sig in SIGNALS), fmt[f](mo[k])] for k, f in _STEP_ROWS]
    rows += [[fmt[f](s[sig][k]) for sig in SIGNALS] for k, f in _ERROR_ROWS]
    return rows


def _causes(report: dict) -> tuple[dict, dict, dict, dict, dict]:
    ex = report["explanation"]
    return (ex["servo_compliance"], ex["force_estimation"], ex["body_dynamics"], ex["contact"],
            ex["attribution_rms_commanded_m"])


def _summary_causes(report: dict) -> list[str]:
    sc, fe, bd, co, att = _causes(report)
    cl = report["contact_loop"]
    mm = _formats(0)["mm"]
    sec = _formats(0)["sec"]
    return [
        f"servo compliance: leg z stiffness {sc['leg_stiffness_n_m']:.0f} N/m in series with c -> "
        f"+{mm(sc['predicted_extra_deflection_m'])} mm predicted, {mm(sc['measured_extra_deflection_m'])} mm measured",
        f"force estimate: step gain {fe['step_gain']:.3f} (contact forces {fe['true_step_gain']:.3f}); reaches 63 % "
        f"after {sec(fe['estimate_63pct_time_s'])} s (contact {sec(fe['contact_63pct_time_s'])} s); fluctuation "
        f"{fe['fluctuation_std_per_leg_n']:.3f} N per leg -> dz {mm(fe['dz_fluctuation_std_m'])} mm; standing "
        f"sum {fe['standing_estimate_sum_n']:.1f} N of {fe['standing_true_sum_n']:.1f} N",
        f"body dynamics: moving mass {bd['moving_mass_kg']:.1f} kg (body + payload {bd['body_and_payload_kg']:.1f}, "
        f"rotor inertia at the feet {bd['armature_at_feet_kg']:.1f}); gearbox friction holds up to "
        f"{bd['friction_band_per_leg_n']:.2f} N per leg ({bd['friction_engaged_per_leg_n']:+.2f} N engaged "
        f"at the step); rigid servos would give omega0 {bd['rigid_servo_omega0_rad_s']:.1f} rad/s, D "
        f"{bd['rigid_servo_damping_ratio']:.2f}",
        f"contact: body drop - FK deflection {mm(co['extra_deflection_m'])} mm, max tilt change "
        f"{co['max_tilt_change_deg']:.3f} deg, min feet in contact {co['feet_in_contact_min']}",
        "RMS of the commanded dz against: " + ", ".join(f"{k} {mm(v)} mm" for k, v in att.items()),
        f"contact loop (analysis.delay_analysis, body held): stable up to {cl['max_stiffness_n_m']:.0f} N/m, legs "
        f"{cl['leg_stiffness_n_m']:.0f} N/m, closed-loop D {cl['closed_loop_damping_ratio']:.3f}",
    ]


def summary_lines(report: dict) -> list[str]:
    """A table sim vs analytic vs lumped model, then the causes in numbers."""
    su = report["setup"]
    tol = 100 * su["settling_tolerance"]
    labels = ("steady deflection (mm)", "overshoot (%)", "peak time (s)", f"settling {tol:g} % (s)",
              "RMS error vs analytic (mm)", "RMS error vs analytic (%)", "RMS error vs model (mm)")
    cells = _table(report, 0)
    rows = [(label, *(c if len(c) == 5 else ["-", *c, "-"])) for label, c in zip(labels, cells, strict=True)]
    head = f"{'quantity':<28}{'analytic':>10}{'commanded':>11}{'measured':>10}{'body':>9}{'model dz':>10}"
    lines = [f"load step {su['force_n']:g} N ({su['payload_kg']:.2f} kg payload) at t = {su['load_time_s']:.3f} s, "
             f"{su['n_stance']} legs: {su['share_per_leg_n']:.2f} N per leg; status {su['status']}", head]
    lines += [f"{r[0]:<28}{r[1]:>10}{r[2]:>11}{r[3]:>10}{r[4]:>9}{r[5]:>10}" for r in rows]
    lines += _summary_causes(report)
    lines += [f"WARNING: {w}" for w in report["warnings"]]
    return lines


def _panel_causes(report: dict) -> list[str]:
    sc, fe, bd, co, att = _causes(report)
    return [
        "1 servo compliance (position loops):",
        f"  leg z stiffness {sc['leg_stiffness_n_m']:.0f} N/m in series",
        f"  with c: +{1e3 * sc['predicted_extra_deflection_m']:.2f} mm predicted,",
        f"  {1e3 * sc['measured_extra_deflection_m']:+.2f} mm measured (FK - dz)",
        "2 force from currents (eq. 3):",
        f"  step gain {fe['step_gain']:.3f}, contact {fe['true_step_gain']:.3f}",
        f"  63 % after {fe['estimate_63pct_time_s']:.3f} s (contact {fe['contact_63pct_time_s']:.3f} s)",
        f"  fluctuation {fe['fluctuation_std_per_leg_n']:.2f} N/leg -> dz {1e3 * fe['dz_fluctuation_std_m']:.2f} mm",
        f"  standing: sees {fe['standing_estimate_sum_n']:.1f} of {fe['standing_true_sum_n']:.1f} N",
        "3 body dynamics:",
        f"  moving mass {bd['moving_mass_kg']:.1f} kg = body+payload {bd['body_and_payload_kg']:.1f}",
        f"  + rotor inertia at the feet {bd['armature_at_feet_kg']:.1f}",
        f"  gearbox friction holds up to {bd['friction_band_per_leg_n']:.2f} N/leg",
        f"  ({bd['friction_engaged_per_leg_n']:+.2f} N engaged), not in the currents",
        f"  rigid servos: omega0 {bd['rigid_servo_omega0_rad_s']:.1f} rad/s, D {bd['rigid_servo_damping_ratio']:.2f}",
        "4 contact:",
        f"  body drop - FK {1e3 * co['extra_deflection_m']:.3f} mm, tilt {co['max_tilt_change_deg']:.3f} deg",
        "",
        "RMS of commanded dz vs (mm):",
        *(f"  {k:<22}{1e3 * v:6.3f}" for k, v in att.items()),
        "",
        "contact loop (analysis, body held):",
        f"  stable up to {report['contact_loop']['max_stiffness_n_m']:.0f} N/m (legs "
        f"{report['contact_loop']['leg_stiffness_n_m']:.0f})",
    ]


def text_block(report: dict) -> list[str]:
    """The figures as lines for the plot's side panel."""
    tol = 100 * report["setup"]["settling_tolerance"]
    labels = ("steady (mm)   ", "overshoot (%) ", "peak t (s)    ", f"settle {tol:g}% (s)",
              "RMS vs an.(mm)" + "       ", "RMS vs an. (%)" + "       ", "RMS vs model  " + "       ")
    out = ["              analytic  cmd   meas   body  model"]
    out += [label + " ".join(c) for label, c in zip(labels, _table(report, 6), strict=True)]
    out += ["", "Why the simulation differs:"]
    out += _panel_causes(report)
    for w in report["warnings"]:
        out += textwrap.wrap(f"WARNING: {w}", 46, subsequent_indent="  ")
    return out
