"""What ``weaver converge`` runs: engine settings (one axis moved from the reference at a time, plus
combinations that are candidates for the ``fast`` profile) x measurement cases x repetitions.

A :class:`Setting` is a set of ``sim.*`` overrides; the reference (1140 Hz = 30 physics steps per 38 Hz
control tick, 50 solver iterations, Bullet's contact defaults) is run ``reps`` times with seeds
``derive_seeds(root, reps)`` to give the run-to-run spread; every other setting runs seed 0 of them, so
its difference to reference run 0 is the physics alone (same terrain, start jitter and servo units).
A :class:`Case` is one thing the reproduction measures (flat walking, a point of an incline limit, the
testbed), shortened to what the metric needs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from weaver_sandbox.sim.engine import REFERENCE_PHYSICS_RATE_HZ
from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies.batch.spec import KEPT_SERIES
from weaver_sandbox.studies.experiments.sets import ControllerSet
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, POSITION

REFERENCE = "reference"


@dataclass(frozen=True)
class Setting:
    """One engine configuration: ``axis`` is the key it moves (``combined`` for several), ``value`` its
    value on that axis (for plots), ``keys`` the ``sim.*`` values it sets."""

    name: str
    axis: str
    value: float
    keys: tuple[tuple[str, float], ...] = ()

    @property
    def overrides(self) -> list[str]:
        return [f"sim.{k}={v:g}" for k, v in self.keys]

    def key(self, name: str, default: float) -> float:
        return dict(self.keys).get(name, default)


@dataclass(frozen=True)
class Case:
    """One measurement: ``kind`` is ``flat`` / ``testbed`` (metrics) or ``walk`` / ``static`` (a verdict)."""

    name: str
    kind: str
    scenario: str
    controller: ControllerSet
    duration_s: float
    extra: tuple[str, ...] = ()


def _rate(hz: float) -> Setting:
    return Setting(f"{hz:g} Hz", "physics_rate_hz", hz, (("physics_rate_hz", hz),))


def _iters(n: int) -> Setting:
    return Setting(f"{n} it", "solver_iterations", n, (("solver_iterations", n),))


def _combo(hz: float, n: int) -> Setting:
    return Setting(f"{hz:g} Hz / {n} it", "combined", hz, (("physics_rate_hz", hz), ("solver_iterations", n)))


def settings(quick: bool = False) -> list[Setting]:
    """The grid, the reference first: rate 570 / 380 / 228 Hz, 10 solver iterations, contactERP 0.04,
    globalCFM 1e-4, one axis at a time. Quick: the rate and iteration axes at one point each."""
    ref = Setting(REFERENCE, REFERENCE, REFERENCE_PHYSICS_RATE_HZ)
    if quick:
        return [ref, _rate(380.0), _iters(20), _combo(380.0, 20)]
    return [ref, *(_rate(hz) for hz in (570.0, 380.0, 228.0)), _iters(10),
            Setting("contact_erp 0.04", "contact_erp", 0.04, (("contact_erp", 0.04),)),
            Setting("global_cfm 1e-4", "global_cfm", 1e-4, (("global_cfm", 1e-4),))]


def _incline(kind: str, cs, angle: float, duration_s: float) -> Case:
    scenario = "incline_walk" if kind == "walk" else "incline_static"
    return Case(f"{kind}_{cs.slug}_{angle:g}", kind, scenario, cs, duration_s, (f"terrain.angle_deg={angle:g}",))


def cases(quick: bool = False) -> list[Case]:
    """Flat walking and the testbed for both controller sets; incline verdicts either side of each
    limit the full reproduction found (impedance + inclination walks 35 deg, not 40, stands 35, not
    40; position stands 50, not 55)."""
    out = [Case(f"flat_{cs.slug}", "flat", "flat", cs, 4.0 if quick else 8.0) for cs in (POSITION, IMPEDANCE)]
    out += [Case(f"testbed_{cs.slug}", "testbed", "testbed", cs, 8.0 if quick else 20.0)
            for cs in (POSITION, IMPEDANCE)]
    if quick:
        return out + [_incline("static", IMPEDANCE, 40.0, 4.0)]
    out += [_incline("walk", IMPEDANCE, a, 15.0) for a in (35.0, 40.0)]
    out += [_incline("static", IMPEDANCE, a, 6.0) for a in (35.0, 40.0)]
    return out + [_incline("static", POSITION, a, 6.0) for a in (50.0, 55.0)]


def spec_tag(setting: Setting, case: Case) -> str:
    return f"{setting.name}|{case.name}"


def plan_study(grid: Sequence[Setting], study_cases: Sequence[Case], *, reps: int = 3, root_seed: int = 0,
               max_duration_s: float | None = None) -> list[bx.RunSpec]:
    """Every run of the study, no folders: the reference's flat and testbed cases ``reps`` times (the
    spread), everything else once on seed 0."""
    seeds = bx.derive_seeds(root_seed, reps)
    keep = (*KEPT_SERIES, "on_terrain")
    specs = []
    for s in grid:
        for c in study_cases:
            repeated = s.axis == REFERENCE and c.kind in ("flat", "testbed")  # verdicts: seed 0 only
            for k, seed in enumerate(seeds if repeated else seeds[:1]):
                d = c.duration_s if max_duration_s is None else min(c.duration_s, max_duration_s)
                ov = bx.run_overrides(c.controller.leg, c.controller.inclination, seed, d,
                                      [*c.extra, *s.overrides])
                specs.append(bx.RunSpec(c.scenario, tuple(ov), c.controller.label, k, seed, spec_tag(s, c),
                                        None, plots=False, keep_series=keep))
    return specs
