"""For each result direction the simulation does not reproduce: the evidence from the runs, as sentences
built from numbers (statuses, slip, torque limits, the Coulomb bound of the foot-ground friction)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from weaver_sandbox.core import paper
from weaver_sandbox.studies.batch.tables import fmt_num
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, POSITION
from weaver_sandbox.studies.reproduce.text import angles, pct, position_run_name, static_text
from weaver_sandbox.studies.reproduce.verdicts import NO, PARTLY


def _walk_evidence(label, angle, j, mu) -> str:
    bound = math.tan(math.radians(angle))
    slip = j.get("foot_slip_m")
    torque = j.get("torque_limit_hit_fraction")
    text = (f"**{label} at {angle:g} deg** {'walks' if j['success'] else 'fails'} ({j['reason']}): mean foot slip "
            f"{fmt_num(None if slip is None else 1000 * float(slip), 3)} mm per stance, "
            f"{fmt_num(None if torque is None else 100 * float(torque), 2)} % of joint samples at the torque limit")
    if mu is not None:
        text += (f"; the foot-ground friction coefficient is {mu:.2f} against tan({angle:g} deg) = {bound:.2f} "
                 f"needed to hold the weight's downhill share")
    if j["success"]:
        text += (". Neither failure cause the paper names (foot slip, servo torque limits) occurs in the simulation "
                 "at this angle.")
    else:
        text += "."
    return text


def _static_evidence(label, angle, j, mu, lim) -> str:
    text = f"**{label} standing on {angle:g} deg** fails ({j['reason']})"
    if j.get("liftoffs_per_s"):
        text += f"; feet lost contact {j['liftoffs_per_s']:.1f} times per second while standing still"
    if mu is not None and angle <= math.degrees(math.atan(mu)):
        text += (f"; friction alone would hold the robot here (coefficient {mu:.2f}, Coulomb limit atan({mu:.2f}) = "
                 f"{math.degrees(math.atan(mu)):.1f} deg)")
    elif mu is not None:
        limit = math.degrees(math.atan(mu))
        stands = paper.LIMITS_DEG[IMPEDANCE.label]["static"]
        text += (f"; with Coulomb friction {mu:.2f} no controller can hold a body at rest on an incline steeper "
                 f"than atan({mu:.2f}) = {limit:.1f} deg (the paper's {stands:g} deg implies a coefficient >= "
                 f"tan {stands:g} = {math.tan(math.radians(stands)):.2f} between rubber feet and carpet)")
    other = angles(lim, POSITION.label, "static").get(angle)
    if other is not None:
        text += f"; position control at {angle:g} deg: {static_text(other)}"
        if other.get("liftoffs_per_s") is not None:
            text += f", {other['liftoffs_per_s']:.1f} contact losses per second"
    return text + "."


def _walking(a: Mapping, c: Mapping, mu) -> list[str]:
    label = IMPEDANCE.label if c["id"] == "imp_walks_30" else POSITION.label
    lo = 30.0 if c["id"] == "imp_walks_30" else 20.0
    return [_walk_evidence(label, angle, j, mu)
            for angle, j in sorted(angles(a["limits"]["controllers"], label, "walk").items()) if lo <= angle <= 30.0]


def _standing(a: Mapping, c: Mapping, mu) -> list[str]:
    lim = a["limits"]["controllers"]
    return [_static_evidence(IMPEDANCE.label, angle, j, mu, lim)
            for angle, j in sorted(angles(lim, IMPEDANCE.label, "static").items()) if not j["success"]]


def _testbed_end(a: Mapping, c: Mapping, mu) -> list[str]:
    bad = [r for r in a["testbed"]["runs"] if r["controller"] == IMPEDANCE.label and r["status"] != "goal_reached"]
    return [f"**{c['claim']}**: " + "; ".join(
        f"seed {r['seed']}: {r['status']} at x = {r['end_x_m']:.2f} m, torque-limit share "
        f"{fmt_num(r['torque_limit_hit_fraction'], 2)}" for r in bad) + "."]


def _position_testbed(a: Mapping, c: Mapping, mu) -> list[str]:
    runs = [r for r in a["testbed"]["runs"] if r["controller"] == POSITION.label]
    return [f"**{c['claim']}**: " + "; ".join(
        f"position run {position_run_name(r['tag'], 'from the start')}: {r['status']} "
        f"at x = {fmt_num(r['end_x_m'], 3)} m, CoT per segment "
        + ", ".join(f"{k} {fmt_num(v, 3)}" for k, v in r["segment_cot"].items())
        + f", {pct(r['torque_limit_hit_fraction'])} % of joint samples at the torque limit"
        for r in runs) + "."]


def _variance(a: Mapping, c: Mapping, mu) -> list[str]:
    tb = a["testbed"]
    seg = "B-D" if c["id"] == "s_bd" else next(iter(tb.get("ranges", {})), "A")
    undefined = [name for name, key in (("same terrain", "variance_reduction_pct"),
                                        ("all runs", "variance_reduction_all_pct"))
                 if None in tb.get(key, {}).get(seg, {}).values() or seg not in tb.get(key, {})]
    text = []
    if c["verdict"] in (NO, PARTLY):
        text.append(f"{c['sandbox']}; negative means the impedance + inclination runs moved the body more than "
                    f"the {tb['position_runs']} position run(s) (pooled) in {seg}")
        stuck = [r for r in tb["runs"] if r["controller"] == IMPEDANCE.label and r["status"] != "goal_reached"]
        if stuck:
            text.append("the impedance runs include runs that did not reach the goal ("
                        + ", ".join(f"{r['status']} at x = {fmt_num(r['end_x_m'], 3)} m" for r in stuck)
                        + "); only their ticks on the terrain count")
    if undefined:
        text.append(f"S_i in {seg} is undefined ({', '.join(undefined)}): the position run(s) have no ticks on the "
                    "terrain with the body centre there (a run stuck before a segment never enters it), or no "
                    "impedance run stayed on the terrain")
    return [f"**{c['claim']}**: " + "; ".join(text) + "."] if text else []


#: check id -> the evidence lines for it (given the analysis, the check and the friction coefficient).
_EVIDENCE = {"imp_walks_30": _walking, "pos_fails_above_20": _walking, "imp_stands_45": _standing,
             "imp_testbed_end": _testbed_end, "pos_testbed_stuck": _position_testbed,
             "s_bd": _variance, "s_a_cot_a": _variance}
#: checks whose evidence is shown whatever the verdict (S_i can be undefined, which the evidence explains)
_ALWAYS = ("s_bd", "s_a_cot_a")


def explanations(a: Mapping, checks: Sequence[Mapping]) -> list[str]:
    """For each check that does not hold: the evidence from the runs, as sentences built from numbers."""
    mus = a["limits"].get("effective_friction") or []
    mu = mus[0] if len(mus) == 1 else None
    lines = []
    for c in checks:
        if (c["verdict"] not in (NO, PARTLY) and c["id"] not in _ALWAYS) or c["id"] not in _EVIDENCE:
            continue
        lines += _EVIDENCE[c["id"]](a, c, mu)
    return lines
