"""Short phrases the reproduction's checks, evidence and report share (judgements and numbers as text)."""

from __future__ import annotations

from collections.abc import Mapping

from weaver_sandbox.studies.batch.tables import fmt_num


def angles(controllers: Mapping, label: str, kind: str) -> dict[float, dict]:
    """Incline judgements of one controller and kind (``"walk"``/``"static"``), by angle in deg."""
    return {x["angle_deg"]: x for x in controllers.get(label, {}).get(kind, {}).get("angles", [])}


def walk_text(j) -> str:
    """A walking judgement in a few words."""
    if j is None:
        return "not tested"
    return ("walks" if j["success"] else "fails") + f" ({j['status']}, climbed {j['progress_m']:.2f} m)"


def static_text(j) -> str:
    """A standing judgement in a few words."""
    if j is None:
        return "not tested"
    slip = "-" if j.get("slip_m") is None else f"{100 * j['slip_m']:.1f} cm"
    if j["status"] != "completed":  # fell / diverged: the status says it
        return ("stands" if j["success"] else "fails") + f" ({j['status']}, feet slid {slip})"
    return ("stands" if j["success"] else "fails") + f" (feet slid {slip})"


def pct(fraction) -> str:
    """A fraction as a percentage, 2 significant digits ("-" if missing)."""
    return fmt_num(None if fraction is None else 100.0 * float(fraction), 2)


def position_run_name(tag: str, start: str) -> str:
    """A testbed run's tag as a name: ``start`` for the run from the start, else what follows ``testbed:``."""
    return tag.replace("testbed:", "").replace("testbed", start)
