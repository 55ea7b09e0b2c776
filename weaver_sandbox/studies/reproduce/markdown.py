"""The reproduction's analysis written as a Markdown report, each sandbox number beside the paper's.

The text is generated from the numbers of :func:`weaver_sandbox.studies.reproduce.analysis.analyse`;
the paper's numbers come from :mod:`weaver_sandbox.core.paper` and are only ever shown beside ours.
"""

from __future__ import annotations

from collections.abc import Mapping

from weaver_sandbox.core import paper
from weaver_sandbox.studies import experiments as ex
from weaver_sandbox.studies.batch.tables import fmt_num, fmt_stats, markdown_table
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, POSITION, SETS, TABLE_V_ANGLES
from weaver_sandbox.studies.reproduce.text import pct, position_run_name
from weaver_sandbox.studies.reproduce.tolerances import CLEARLY_HIGHER_COT_RATIO
from weaver_sandbox.studies.reproduce.verdicts import NOT_TESTED, YES

LABELS = tuple(s.label for s in SETS)


def verdict_md(verdict: str) -> str:
    """A verdict in a Markdown table: bold unless "yes" or "not tested"."""
    return verdict if verdict in (YES, NOT_TESTED) else f"**{verdict}**"


def _pm(stats: Mapping, digits: int = 3) -> str:
    return fmt_stats(stats, digits) if stats else "-"


def _paper_pm(v) -> str:
    if v is None:
        return "not possible"
    return f"{v[0]:g} +- {v[1]:g}"


def _lim(entry: Mapping) -> str:
    s, f = entry.get("steepest_success_deg"), entry.get("first_failure_deg")
    text = "none" if s is None else f"{s:g} deg"
    return text + (f" (fails at {f:g} deg)" if f is not None else " (no failure tested)")


def _figure(figures: Mapping[str, str], key: str, caption: str, before: bool = True) -> list[str]:
    if key not in figures:
        return []
    return ([""] if before else []) + [f"![{caption}]({figures[key]})", ""]


def _header(a: Mapping) -> list[str]:
    cfg = a["config"]
    L = ["# Weaver in the sandbox: the paper's experiments (section IV) reproduced", ""]
    mode = "full (the paper's repetition counts)" if cfg["full"] else \
        "quick (fewer runs; `--full` for the paper's counts)"
    L += [f"Mode: {mode}. {a['n_runs']} runs, root seed {cfg['root_seed']}"
          + (f", {a['wall_time_s']:.0f} s wall time" if a.get("wall_time_s") else "")
          + (f", commit `{a['commit']}`" if a.get("commit") else "") + ". "
          "Controllers: **position** (stiff position control, inclination off) and **impedance + inclination** "
          "(eqs. 20-21 and 15-19 with the paper's parameters). Each sandbox number stands beside the paper's; "
          "nothing is tuned to match.", ""]
    if cfg.get("max_duration_s"):
        L += [f"**Smoke test: every run was capped at {cfg['max_duration_s']:g} s of simulated time, so these are "
              "not the paper's experiments.**", ""]
    L += ["## The paper's claims", "", "'yes' only where the claim holds in direction and within the tolerance "
          "stated beside it; 'partly' where only the direction (or a part) holds; testbed claims count only runs "
          "and ticks on the terrain.", "", markdown_table(
              ["claim", "paper", "sandbox", "verdict", "tolerance for 'yes'"],
              [[c["claim"], c["paper"], c["sandbox"], verdict_md(c["verdict"]), c["tolerance"]]
               for c in a["checks"]]), ""]
    if a["explanations"]:
        L += ["### Where the simulation differs, and the evidence", ""]
        L += [f"- {e}" for e in a["explanations"]]
        L.append("")
    return L


def _differences_flat(t4: Mapping) -> list[str]:
    """A line on how the flat numbers compare in direction with the paper's."""
    pos, imp = t4[POSITION.label]["cot"].get("mean"), t4[IMPEDANCE.label]["cot"].get("mean")
    if pos is None or imp is None:
        return []
    p = paper.TABLE_IV
    paper_ratio = p[IMPEDANCE.label]["cot"][0] / p[POSITION.label]["cot"][0]
    ratio = imp / pos
    same = (ratio > 1) == (paper_ratio > 1)
    pw = t4[POSITION.label]["mean_power_w"].get("mean")
    if abs(ratio - 1.0) < 0.05:
        verdict = (f"about equal (the paper's impedance controller paid {100 * (paper_ratio - 1):.0f} % more, "
                   "attributed to extra leg motion after impacts).")
    elif same:
        verdict = "same direction."
    else:
        verdict = ("**opposite direction**: in the sandbox the compliant legs cost less energy on flat ground (the "
                   "paper attributes its higher CoT to extra leg motion after impacts).")
    lines = ["", f"CoT ratio impedance + inclination / position: {ratio:.2f} (paper {paper_ratio:.2f}): {verdict}"]
    if pw is not None:
        lines.append(f"Absolute power of position control is {pw / p[POSITION.label]['mean_power_w'][0]:.2f} x the "
                     "paper's (sandbox: servo models fitted to the datasheets + the 12 W estimate; paper: the "
                     "battery's measured U I).")
    return lines


def _table_iv(a: Mapping, figures: Mapping[str, str]) -> list[str]:
    t4, p4 = a["table_iv"], paper.TABLE_IV
    L = ["## Table IV: flat terrain", "",
         f"Scenario `flat`, {a['config']['runs_flat']} run(s) per controller (paper: {paper.TABLE_IV_RUNS}), mean +- "
         "sample std. Power = the 30 servo models' electrical power from the 14.8 V supply + a constant 12 W for the "
         "on-board PC and electronics (`metrics.ELECTRONICS_POWER_W`, an estimate). The paper's row 'impedance "
         "control' is compared with impedance + inclination (on flat ground the inclination controller has nothing "
         "to correct).", ""]
    rows = []
    for label in LABELS:
        s, p = t4[label], p4[label]
        rows.append([label, _pm(s["mean_power_w"]), _paper_pm(p["mean_power_w"]), _pm(s["mean_velocity_mps"]),
                     _paper_pm(p["mean_velocity_mps"]), _pm(s["cot"]), _paper_pm(p["cot"]), ", ".join(s["statuses"])])
    L.append(markdown_table(["controller", "power W", "paper", "velocity m/s", "paper", "CoT", "paper", "status"],
                               rows))
    return L + _differences_flat(t4) + _figure(figures, "table_iv", "Table IV")


def _table_v(a: Mapping, figures: Mapping[str, str]) -> list[str]:
    t5 = a["table_v"]
    L = ["## Table V: walking up an incline", "",
         f"Scenario `{ex.WALK_SCENARIO}`: a plane incline, friction 1.0 (rubber on carpet), the robot starting on "
         f"it; {a['config']['runs_incline']} run(s) per angle and controller. CoT over the run; `fails` where no run "
         "succeeded (criteria under incline limits).", ""]
    rows = []
    for a_deg in TABLE_V_ANGLES:
        cells = [f"{a_deg:g}"]
        for label in LABELS:
            r = t5[f"{a_deg:g}"][label]
            cot = _pm(r["cot_success"]) if r["n_success"] else f"fails ({', '.join(r['statuses'])})"
            cells += [cot, _paper_pm(paper.TABLE_V[a_deg][label]), _pm(r["velocity"], 2)]
        rows.append(cells)
    L.append(markdown_table(["incline deg", "CoT position", "paper", "v m/s", "CoT imp. + incl.", "paper",
                                "v m/s"], rows))
    red = t5.get("cot_reduction_20deg_pct")
    L += ["", f"CoT reduction at 20 deg by impedance + inclination: **{fmt_num(red, 3)} %** "
          f"(paper {paper.COT_REDUCTION_20DEG_PCT} %).", ""]
    return L + _figure(figures, "table_v", "Table V", before=False)


def _judgement_rows(entries) -> list[list[str]]:
    return [[label, f"{j['angle_deg']:g}", "yes" if j["success"] else "no", j["reason"]] for label, j in entries]


def _limits(a: Mapping, figures: Mapping[str, str]) -> list[str]:
    lim = a["limits"]
    c = lim["criteria"]
    L = ["## Incline limits", "", f"- walking up (`{c['walk']['scenario']}`): {c['walk']['success']}",
         f"- standing (`{c['static']['scenario']}`): {c['static']['success']}", ""]
    rows = []
    for label in LABELS:
        k = lim["controllers"].get(label, {})
        pl = paper.LIMITS_DEG[label]
        rows.append([label, _lim(k.get("walk", {})), f"{pl['walk']:g} deg", _lim(k.get("static", {})),
                     f"{pl['static']:g} deg"])
    L.append(markdown_table(["controller", "walks up to (first failure)", "paper", "stands up to (first failure)",
                                "paper"], rows))
    for kind, title in (("walk", "Walking runs"), ("static", "Standing runs")):
        rows = _judgement_rows((label, j) for label in LABELS
                               for j in lim["controllers"].get(label, {}).get(kind, {}).get("angles", []))
        if rows:
            L += ["", f"{title}:", "", markdown_table(["controller", "deg", "success", "why"], rows)]
    if lim.get("edge"):
        rows = _judgement_rows((label, j) for label, js in lim["edge"].items() for j in js)
        L += ["", "Walking onto the incline from the flat floor (`slope_<deg>` scenarios, 0.6 m run-up: the concave "
              "edge at the incline's foot is part of the test; not a paper number):", "",
              markdown_table(["controller", "deg", "success", "why"], rows)]
    return L + _figure(figures, "incline", "Incline limits")


def _testbed_intro(tb: Mapping) -> list[str]:
    segs = ", ".join(f"{k} {v[0]:g}-{v[1]:g} m" for k, v in tb["segments"].items())
    return [f"Scenario `testbed` (segments {segs} of world x). {tb['impedance_runs']} impedance + inclination runs "
            f"(paper: {paper.TESTBED['impedance_runs']}) with seeds of `SeedSequence(root)` (each seed draws its own "
            "stone placement on the fixed layout); 2 position runs as in the paper: one from the start and one "
            "repositioned with its rear feet inside segment B (same seed as impedance run 1). S_i (eq. 23) from the "
            "ground-truth roll/pitch, ticks selected by the body's x in the segment, reference = the pooled position "
            "runs. The paper's runs share one physical testbed; here each seed draws its own stones, so S_i is given "
            f"for the {tb.get('paired_impedance_runs', 0)} impedance run(s) on the position runs' seed (same terrain) "
            "and for all impedance runs (other terrains too); the check needs both. Only runs and ticks on the "
            "terrain count (a run that left it: its ticks before it left, if recorded, else none).", ""]


def _variance_table(tb: Mapping) -> str:
    s, s_all = tb["variance_reduction_pct"], tb.get("variance_reduction_all_pct", {})
    rows = []
    for seg, p in paper.TESTBED.items():
        if not isinstance(p, dict):
            continue
        v, w = s.get(seg, {}), s_all.get(seg, {})
        rows.append([seg, fmt_num(v.get("s_roll_pct"), 3), fmt_num(w.get("s_roll_pct"), 3),
                     f"{p['s_roll_pct']:g}", fmt_num(v.get("s_pitch_pct"), 3),
                     fmt_num(w.get("s_pitch_pct"), 3), f"{p['s_pitch_pct']:g}"])
    return markdown_table(["segment", "S_roll % (same terrain)", "S_roll % (all runs)", "paper",
                              "S_pitch % (same terrain)", "S_pitch % (all runs)", "paper"], rows)


def _testbed_cot(tb: Mapping) -> list[str]:
    ca = tb["cot_A"]
    L = ["", f"CoT in segment A: impedance + inclination {_pm(ca[IMPEDANCE.label])}, position "
         f"{_pm(ca[POSITION.label])}; reduction **{fmt_num(tb.get('cot_reduction_A_pct'), 3)} %** (paper "
         f"{paper.TESTBED['cot_reduction_A_pct']} %). Whole run: impedance + inclination "
         f"{_pm(tb['cot_whole'][IMPEDANCE.label])}, position from the start "
         f"{_pm(tb['cot_whole'][POSITION.label])}.", ""]
    a0 = tb["segments"][next(iter(tb["segments"]))][0] if tb["segments"] else None
    before = [r for r in tb["runs"] if r["controller"] == POSITION.label and r["tag"] == "testbed"
              and r["end_x_m"] is not None and a0 is not None and r["end_x_m"] < a0]
    if tb.get("cot_reduction_A_pct") is None and before:
        L += ["The CoT reduction in A is undefined: the position run from the start got "
              + ", ".join(f"{r['status']} at x = {r['end_x_m']:.2f} m" for r in before)
              + f", its body centre short of A (x >= {a0:g} m), so it has no ticks in A (its CoT there tends to "
              "infinity, as in the paper's fig. 12).", ""]
    return L


def _testbed_runs(tb: Mapping) -> str:
    rows = [[r["controller"], position_run_name(r["tag"], "from start"), str(r["seed"]),
             r["status"], f"{r['start_x_m']:.2f}", fmt_num(r["end_x_m"], 3), fmt_num(r["cot"], 3),
             " / ".join(fmt_num(v, 3) for v in r["segment_cot"].values()), pct(r["torque_limit_hit_fraction"])]
            for r in tb["runs"]]
    return markdown_table(["controller", "run", "seed", "status", "start x m", "end x m", "CoT",
                              f"CoT {' / '.join(tb['segments'])}", "% at torque limit"], rows)


_TESTBED_FIGURES = (("fig12", "CoT and roughness along the testbed (cf. fig. 12)"),
                    ("fig13", "Phase planes of roll and pitch per segment (cf. fig. 13)"),
                    ("testbed_roll_pitch", "Roll and pitch over time on the testbed"))


def _testbed(a: Mapping, figures: Mapping[str, str]) -> list[str]:
    tb = a["testbed"]
    L = ["## Multi-terrain testbed", ""]
    if not tb.get("impedance_runs"):
        return L + ["No testbed runs."]
    L += _testbed_intro(tb) + [_variance_table(tb)] + _testbed_cot(tb) + [_testbed_runs(tb)]
    for key, cap in _TESTBED_FIGURES:
        L += _figure(figures, key, cap)
    return L


def _method_notes() -> list[str]:
    return [
        "", "## Method notes", "",
        "- Runs: `weaver reproduce` builds every run from the built-in scenarios with controller and angle "
        "overrides only; each run's folder under `runs/` holds the resolved scenario (to repeat it exactly), the "
        "time series, metrics and plots. `runs.csv` lists all runs, `reproduce.json` all numbers of this report.",
        "- Seeds: run k of every experiment uses child k of `numpy.random.SeedSequence(root seed)`, the same for "
        "both controllers (paired runs). Position control ignores the sensor noise on flat ground, so its "
        "repetitions can be identical: the sandbox's spread is not the paper's run-to-run spread.",
        "- Spawn: on a planar incline the robot is set down aligned with the plane (not dropped level onto it).",
        f"- CoT = P / (m g v) with m = {paper.MASS_KG:g} kg, v the forward velocity of the body over the run (or "
        "segment); a run without progress has CoT = inf. 'Clearly higher' CoT means >= "
        f"{CLEARLY_HIGHER_COT_RATIO:g} x.",
        ""]


def report_markdown(a: Mapping, figures: Mapping[str, str]) -> str:
    """The report (Markdown); ``figures``: name -> relative path of the PNGs written beside it."""
    L = _header(a) + _table_iv(a, figures) + _table_v(a, figures) + _limits(a, figures) + _testbed(a, figures)
    return "\n".join(L + _method_notes())
