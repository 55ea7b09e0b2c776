"""The reproduction report's figures (tables IV and V, incline limits, testbed figs. 12-13), as PNG."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from weaver_sandbox.core import paper
from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies import experiments as ex
from weaver_sandbox.studies.reproduce.analysis import tagged
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, SETS, TABLE_V_ANGLES
from weaver_sandbox.studies.reproduce.text import position_run_name


def _table_v_series(ax, a: Mapping, k: int, cs: ex.ControllerSet, color) -> None:
    """One controller's sandbox CoT (mean +- std, crosses where it fails) and the paper's beside it."""
    xs, ms, ss, fails = [], [], [], []
    for a_deg in TABLE_V_ANGLES:
        st = a["table_v"][f"{a_deg:g}"][cs.label]["cot_success"]
        if st.get("mean") is not None:
            xs.append(a_deg - 0.4 + 0.8 * k)
            ms.append(st["mean"])
            ss.append(st["std"] or 0.0)
        else:
            fails.append(a_deg - 0.4 + 0.8 * k)
        ref = paper.TABLE_V[a_deg][cs.label]
        if ref is not None:
            ax.errorbar(a_deg + 0.4 + 0.8 * k, ref[0], yerr=ref[1], fmt="D", mfc="none", color=color,
                        capsize=4, label=f"{cs.label}: paper" if a_deg == 10.0 else None)
    ax.errorbar(xs, ms, yerr=ss, fmt="o", color=color, capsize=4, ms=8, label=f"{cs.label}: sandbox")
    if fails:
        ax.plot(fails, [1.5] * len(fails), "x", color=color, ms=12, mew=3, label=f"{cs.label}: sandbox fails")


def plot_table_v(a: Mapping, path=None):
    """CoT against incline angle per controller (log scale): sandbox mean +- std, paper as open diamonds.
    The Figure without ``path``, else the PNG's Path (:func:`weaver_sandbox.viz.output.figure_or_png`)."""
    from matplotlib.figure import Figure

    from weaver_sandbox.viz.output import figure_or_png
    from weaver_sandbox.viz.plots import series_color

    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.subplots()
    for k, cs in enumerate(SETS):
        _table_v_series(ax, a, k, cs, series_color(k))
    ax.set_yscale("log")
    ax.set_xticks(TABLE_V_ANGLES, [f"{x:g} deg" for x in TABLE_V_ANGLES])
    ax.set_xlabel("incline")
    ax.set_ylabel("cost of transport (-), log scale")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(fontsize="small")
    ax.set_title("Table V: CoT walking up an incline, sandbox vs paper")
    return figure_or_png(fig, path)


def _testbed_figures(tb: Sequence[bx.RunRecord], a: Mapping, folder: Path, figs: dict[str, str]) -> None:
    from weaver_sandbox.viz import plots

    groups = {cs.label: [r.series for r in tb if r.label == cs.label and len(r.series["t_s"]) >= 2] for cs in SETS}
    groups = {k: v for k, v in groups.items() if v}
    segments = next((r.segments for r in tb if r.segments), {})
    if IMPEDANCE.label in groups:
        ordered = {IMPEDANCE.label: groups[IMPEDANCE.label], **{k: v for k, v in groups.items()
                                                               if k != IMPEDANCE.label}}
        plots.plot_testbed_cot(ordered, folder / "fig12_testbed_cot.png", bin_edges_m=ex.testbed_bins(segments),
                               band=IMPEDANCE.label, segments=segments,
                               title="Testbed: CoT (impedance + inclination mean +- std, position runs) and R_a")
        figs["fig12"] = "fig12_testbed_cot.png"
    ranges = {k: tuple(v) for k, v in a["testbed"].get("ranges", {}).items()}
    shown = testbed_run_groups(tb)
    plots.plot_phase_planes(shown, folder / "fig13_phase_planes.png", segments=ranges or None,
                            title="Testbed phase planes: position runs vs impedance + inclination run 1")
    figs["fig13"] = "fig13_phase_planes.png"
    plots.plot_roll_pitch(shown, folder / "testbed_roll_pitch.png",
                          title="Testbed: body roll and pitch, every run named (time from each run's start)")
    figs["testbed_roll_pitch"] = "testbed_roll_pitch.png"


def testbed_run_groups(tb: Sequence[bx.RunRecord]) -> dict[str, list]:
    """One group per shown testbed run, named by controller, repetition, start and status: the first
    impedance + inclination run and every position run (each gets its own colour and line style)."""
    imp = [r for r in tb if r.label == IMPEDANCE.label][:1]
    runs = imp + [r for r in tb if r.label != IMPEDANCE.label]
    out = {}
    for r in runs:
        if len(r.series.get("t_s", ())) < 2:
            continue
        start = position_run_name(r.spec.tag, "from start")
        out[f"{r.label} run {r.spec.run_index + 1} ({start}): {r.status}"] = [r.series]
    return out


def write_figures(records: Sequence[bx.RunRecord], a: Mapping, folder: Path) -> dict[str, str]:
    """All report figures into ``folder``; returns name -> file name."""
    from weaver_sandbox.viz import plots
    from weaver_sandbox.viz.incline import plot_incline

    figs: dict[str, str] = {}
    flat = tagged(records, "flat")
    if flat:
        summaries = {cs.label: [r.metrics for r in flat if r.label == cs.label] for cs in SETS}
        plots.plot_metric_comparison(summaries, folder / "table_iv.png", paper=paper.TABLE_IV,
                                     title="Table IV: flat terrain, sandbox (mean +- std) vs paper")
        figs["table_iv"] = "table_iv.png"
    if tagged(records, "walk"):
        plot_table_v(a, folder / "table_v.png")
        figs["table_v"] = "table_v.png"
        plot_incline({"controllers": a["limits"]["controllers"]}, folder / "incline.png")
        figs["incline"] = "incline.png"
    tb = tagged(records, "testbed")
    if tb:
        _testbed_figures(tb, a, folder, figs)
    return figs
