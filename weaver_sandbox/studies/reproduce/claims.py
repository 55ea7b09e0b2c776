"""The paper's claims (issues 5 and 14), each judged against the reproduction's analysis.

A check is a :class:`.verdicts.Claim`: ``id``, ``claim``, ``paper`` (the paper's result, from
:mod:`weaver_sandbox.core.paper`), ``sandbox`` (what the runs show), ``tolerance`` (when the verdict is
"yes", numbers in :mod:`.tolerances`) and its :class:`.verdicts.Verdict`. Flat ground and incline first,
then the testbed: only runs that stayed on the testbed count there -- a run with any status other than
``goal_reached`` did not traverse it, and a run that left the terrain is no evidence of getting stuck;
S_i uses on-terrain ticks only (:func:`weaver_sandbox.studies.reproduce.analysis.on_terrain_series`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

from weaver_sandbox.core import paper
from weaver_sandbox.core.termination import Status
from weaver_sandbox.studies.batch.tables import fmt_num
from weaver_sandbox.studies.experiments import STATIC_MAX_SLIP_M, WALK_MIN_PROGRESS_M
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, POSITION
from weaver_sandbox.studies.reproduce.text import angles, static_text, walk_text
from weaver_sandbox.studies.reproduce.tolerances import (
    CLEARLY_HIGHER_COT_RATIO,
    FLAT_COT_RATIO_TOL,
    REDUCTION_TOL_PP,
    S_TOL_PP,
    TABLE_IV_REL_TOL,
)
from weaver_sandbox.studies.reproduce.verdicts import NO, NOT_TESTED, PARTLY, YES, Claim, Verdict, claim, graded

#: Statuses that show a run got stuck (not: left the terrain, reached the goal, ran out of time).
STUCK_STATUSES = (Status.STUCK, Status.FELL)


def _table_iv_check(t4: Mapping) -> Claim:
    keys = (("mean_power_w", "W", 3), ("mean_velocity_mps", "m/s", 2), ("cot", "", 3))
    p = paper.TABLE_IV[POSITION.label]
    ours = [t4[POSITION.label][k].get("mean") for k, _, _ in keys]
    text = " / ".join(f"{fmt_num(v, d)} {u}".strip() for v, (_, u, d) in zip(ours, keys, strict=True))
    cited = " / ".join(f"{p[k][0]:g} {u}".strip() for k, u, _ in keys)
    if any(v is None for v in ours):
        return claim("flat_table_iv", "table IV flat: power / velocity / CoT (position)", cited, text, NOT_TESTED,
                      f"each within {100 * TABLE_IV_REL_TOL:g} % of the paper's mean")
    rel = [abs(float(v) / p[k][0] - 1.0) for v, (k, _, _) in zip(ours, keys, strict=True)]
    verdict = YES if max(rel) <= TABLE_IV_REL_TOL else PARTLY if all(0.5 <= float(v) / p[k][0] <= 2.0 for v, (
        k, _, _) in zip(ours, keys, strict=True)) else NO
    return claim("flat_table_iv", "table IV flat: power / velocity / CoT (position)", cited,
                  text + f" (off by up to {100 * max(rel):.0f} %)", verdict,
                  f"each within {100 * TABLE_IV_REL_TOL:g} % of the paper's mean ('partly': within a factor 2)")


def _flat_ratio_check(t4: Mapping) -> Claim:
    p4 = paper.TABLE_IV
    want = p4[IMPEDANCE.label]["cot"][0] / p4[POSITION.label]["cot"][0]
    pos, imp = t4[POSITION.label]["cot"].get("mean"), t4[IMPEDANCE.label]["cot"].get("mean")
    ratio = None if pos is None or imp is None else float(imp) / float(pos)
    verdict = NOT_TESTED if ratio is None else graded(ratio > 1.0, abs(ratio - want) <= FLAT_COT_RATIO_TOL)
    return claim("flat_cot_ratio", "impedance + inclination costs more on flat ground (CoT ratio to position)",
                  f"{want:.2f}", fmt_num(ratio, 3), verdict,
                  f"ratio > 1 and within +-{FLAT_COT_RATIO_TOL:g} of {want:.2f}")


def _cot_mean(deg: float, label: str) -> float:
    """The paper's mean CoT walking up ``deg`` with controller set ``label`` (Table V)."""
    ref = paper.TABLE_V[deg][label]
    if ref is None:
        raise ValueError(f"Table V has no CoT of {label} at {deg:g} deg")
    return ref[0]


def _table_v_check(t5: Mapping) -> Claim:
    pairs = {k: (t5[k][POSITION.label]["cot_success"].get("mean"), t5[k][IMPEDANCE.label]["cot_success"].get("mean"))
             for k in ("10", "20") if k in t5}
    tv = {d: (_cot_mean(d, POSITION.label), _cot_mean(d, IMPEDANCE.label)) for d in (10.0, 20.0)}  # (pos, imp)
    want = {f"{d:g}": 100.0 * (1.0 - tv[d][1] / tv[d][0]) for d in (10.0, 20.0)}
    cited = ", ".join(f"{tv[d][1]:g} vs {tv[d][0]:g} ({d:g} deg, "
                      f"{want[f'{d:g}']:.0f} % lower)" for d in (10.0, 20.0))
    tested = {k: (p, i) for k, (p, i) in pairs.items() if p is not None and i is not None}
    lower = [i < p for p, i in tested.values()]
    close = [abs(100.0 * (1.0 - i / p) - want[k]) <= REDUCTION_TOL_PP for k, (p, i) in tested.items()]
    verdict = NOT_TESTED if len(tested) < 2 else graded(all(lower), all(close), any(lower))
    text = "; ".join(f"{k} deg: {fmt_num(i, 3)} vs {fmt_num(p, 3)}"
                     + ("" if p is None or i is None else f" ({100.0 * (1.0 - i / p):.0f} % lower)")
                     for k, (p, i) in pairs.items())
    return claim("imp_lower_cot_incline", "walking up 10 and 20 deg, impedance + inclination has the lower CoT",
                  cited, text or "-", verdict,
                  f"lower at both angles, each reduction within {REDUCTION_TOL_PP:g} percentage points of the paper's "
                  "('partly': lower, reduction off, or lower at one angle)")


def _incline_checks(a: Mapping) -> list[Claim]:
    lim = a["limits"]["controllers"]
    imp_w, pos_w = angles(lim, IMPEDANCE.label, "walk"), angles(lim, POSITION.label, "walk")
    ok30 = imp_w.get(30.0)
    above = [v["success"] for k, v in pos_w.items() if 20.0 < k <= 30.0]
    at20 = pos_w.get(20.0)
    pos_verdict = NOT_TESTED if not above else graded(
        not any(above), at20 is None or at20["success"], not all(above))
    st = {k: v for k, v in angles(lim, IMPEDANCE.label, "static").items() if k >= 45.0}
    limits = paper.LIMITS_DEG
    walk_tol = f"goal reached, or the run completed after climbing >= {WALK_MIN_PROGRESS_M:g} m"
    return [
        claim("imp_walks_30", "impedance + inclination walks up 30 deg",
               f"yes (walks up to {limits[IMPEDANCE.label]['walk']:g} deg)", walk_text(ok30),
               NOT_TESTED if ok30 is None else YES if ok30["success"] else NO, walk_tol),
        claim("pos_fails_above_20", "position control without inclination fails above ~20 deg",
               f"walks up to {limits[POSITION.label]['walk']:g} deg, 30 deg not possible",
               "; ".join(f"{k:g} deg: {walk_text(v)}" for k, v in sorted(pos_w.items())), pos_verdict,
               f"every angle in (20, 30] deg fails, 20 deg walks ({walk_tol}); 'partly': some fail, or 20 deg too"),
        _table_v_check(a["table_v"]),
        claim("imp_stands_45", "with inclination control the robot stands on >= 45 deg",
               f"statically stable up to {limits[IMPEDANCE.label]['static']:g} deg",
               "; ".join(f"{k:g} deg: {static_text(v)}"
                         for k, v in sorted(angles(lim, IMPEDANCE.label, 'static').items())) or "-",
               NOT_TESTED if not st else YES if any(v["success"] for v in st.values()) else NO,
               f"stands on 45 deg or steeper: no fall, no foot slides >= {100 * STATIC_MAX_SLIP_M:g} cm"),
    ]


def _left(runs) -> int:
    return sum(not r.get("on_terrain", True) for r in runs)


def _end_check(tb: Mapping) -> Claim:
    imp = [r for r in tb["runs"] if r["controller"] == IMPEDANCE.label]
    n, g = len(imp), sum(r["status"] == Status.GOAL_REACHED for r in imp)
    off = _left(imp)
    text = f"{g} of {n} runs reached the goal" + (f" ({off} left the terrain)" if off else "")
    verdict = YES if g == n else PARTLY if 2 * g >= n else NO
    return claim("imp_testbed_end", "on the testbed impedance + inclination reaches the end",
                  f"all {paper.TESTBED['impedance_runs']} runs traverse it", text, verdict,
                  "every run reaches the goal on the terrain (status goal_reached); 'partly': at least half")


def _stuck_text(r: Mapping, ratio) -> str:
    where = "from start" if r["tag"] == "testbed" else r["tag"].replace("testbed:", "")
    return (f"{where}: {r['status']} at x = {fmt_num(r['end_x_m'], 3)} m, CoT {fmt_num(r['cot'], 3)}"
            + ("" if ratio is None else f" ({ratio:.2f} x impedance's)"))


def _position_stuck_check(tb: Mapping) -> Claim:
    runs = [r for r in tb["runs"] if r["controller"] == POSITION.label]
    on = [r for r in runs if r.get("on_terrain", True)]
    imp_cot = tb["cot_whole"][IMPEDANCE.label].get("mean")
    texts, ok = [], []
    for r in on:
        finite = r["tag"] == "testbed" and imp_cot is not None and r["cot"] not in (None, "inf")
        ratio = float(r["cot"]) / imp_cot if finite else None
        texts.append(_stuck_text(r, ratio))
        higher = ratio is not None and ratio >= CLEARLY_HIGHER_COT_RATIO
        ok.append(r["status"] in STUCK_STATUSES or higher)
    texts += [f"{'from start' if r['tag'] == 'testbed' else 'repositioned'}: left the terrain (not counted)"
              for r in runs if not r.get("on_terrain", True)]
    verdict = NOT_TESTED if not on else graded(all(ok), True, any(ok))
    return claim("pos_testbed_stuck", "position control gets stuck on the testbed (from the start, and again after "
                  "being repositioned into B)", "stuck in A, and again in D after repositioning",
                  "; ".join(texts) or "-", verdict,
                  f"each position run on the terrain gets stuck or falls (the run from the start: or pays >= "
                  f"{CLEARLY_HIGHER_COT_RATIO:g} x impedance's CoT); 'partly': one of them")


def _s_pair(s: Mapping) -> str:
    return f"{fmt_num(s.get('s_roll_pct'), 3)} / {fmt_num(s.get('s_pitch_pct'), 3)} %"


def _graded_pct(values: list, targets: list) -> Verdict:
    """Verdict over (value, paper) pairs in percent: all positive and within :data:`S_TOL_PP`."""
    pairs = [(float(v), t) for v, t in zip(values, targets, strict=True) if v is not None]
    if not pairs:
        return NOT_TESTED
    direction = all(v > 0 for v, _ in pairs)
    within = len(pairs) == len(values) and all(abs(v - t) <= S_TOL_PP for v, t in pairs)
    return graded(direction, within, any(v > 0 for v, _ in pairs))


def _s_values(tb: Mapping, seg: Literal["A", "B-D"]) -> tuple[list, list, str]:
    """S_roll, S_pitch of the paired and the pooled runs in ``seg``, the paper's, and the text."""
    p = paper.TESTBED[seg]
    paired = tb.get("variance_reduction_pct", {}).get(seg, {})
    pooled = tb.get("variance_reduction_all_pct", {}).get(seg, {})
    values = [paired.get("s_roll_pct"), paired.get("s_pitch_pct"), pooled.get("s_roll_pct"),
              pooled.get("s_pitch_pct")]
    targets = [p["s_roll_pct"], p["s_pitch_pct"]] * 2
    text = (f"{_s_pair(paired)} same terrain ({tb.get('paired_impedance_runs', 0)} run(s)), {_s_pair(pooled)} all "
            f"{tb.get('on_terrain_impedance_runs', 0)} impedance run(s) on the terrain")
    return values, targets, text


def _s_bd_check(tb: Mapping) -> Claim:
    values, targets, text = _s_values(tb, "B-D")
    p = paper.TESTBED["B-D"]
    return claim("s_bd", "testbed S_roll / S_pitch in B-D", f"{p['s_roll_pct']:.0f} / {p['s_pitch_pct']:.0f} %",
                  text, _graded_pct(values, targets),
                  f"positive and within {S_TOL_PP:g} percentage points of the paper's, both for the impedance runs on "
                  "the position runs' terrain and for all impedance runs ('partly': some positive); on-terrain ticks")


def _s_a_check(tb: Mapping) -> Claim:
    values, targets, text = _s_values(tb, "A")
    p = paper.TESTBED["A"]
    red = tb.get("cot_reduction_A_pct")
    return claim("s_a_cot_a", "testbed S_roll / S_pitch and CoT reduction in A",
                  f"{p['s_roll_pct']:.0f} / {p['s_pitch_pct']:.0f} %, {paper.TESTBED['cot_reduction_A_pct']:g} %",
                  f"{text}; CoT reduction {fmt_num(red, 3)} %",
                  _graded_pct(values + [red], targets + [paper.TESTBED["cot_reduction_A_pct"]]),
                  f"as for B-D, and the CoT reduction within {S_TOL_PP:g} percentage points; undefined where the "
                  "position runs never enter A")


def testbed_checks(tb: Mapping) -> list[Claim]:
    """The testbed claims (none if there were no testbed runs)."""
    if not tb.get("impedance_runs"):
        return []
    return [_end_check(tb), _position_stuck_check(tb), _s_bd_check(tb), _s_a_check(tb)]


def direction_checks(a: Mapping) -> list[Claim]:
    """The paper's claims, each with the sandbox's evidence, its tolerance and the verdict (module doc)."""
    return ([_table_iv_check(a["table_iv"]), _flat_ratio_check(a["table_iv"])] + _incline_checks(a)
            + testbed_checks(a["testbed"]))
