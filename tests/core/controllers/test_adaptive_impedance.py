"""The ``adaptive_impedance`` leg plug-in: parameters checked at load, terrain estimate, hysteresis and
rate limit of the schedule, stability over the schedule (and its refusal), the recorder's column."""

import math

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.core.analysis import schedule
from weaver_sandbox.core.controllers import build_controller, registry
from weaver_sandbox.core.controllers.adaptive_impedance import SOFT, STIFF, TerrainEstimate
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import feet_in_body, nominal_stance_q
from weaver_sandbox.studies.experiments import parse_controller_set

DT = 1.0 / 38.0


def make(**params):
    return registry.make("adaptive_impedance", dt_s=DT, **params)


def test_registered_as_a_leg_plugin_and_resolves_with_inclination():
    assert "adaptive_impedance" in registry.available("leg")
    cs = parse_controller_set("adaptive_impedance+inclination")
    assert (cs.leg, cs.inclination) == ("adaptive_impedance", True)


@pytest.mark.parametrize("bad, key", [
    ({"c_soft_n_per_m": 30000.0}, "c_soft_n_per_m"),
    ({"ra_stiff_m": 0.003}, "ra_stiff_m"),
    ({"incline_stiff_deg": 12.0}, "incline_stiff_deg"),
    ({"soften_rate_per_s": 0.0}, "soften_rate_per_s"),
    ({"filter_tau_s": -1.0}, "filter_tau_s"),
    ({"start": "maybe"}, "start"),
    ({"damping_ratio": -0.1}, "damping_ratio"),
    ({"c_sof_n_per_m": 1.0}, "c_sof_n_per_m"),
])
def test_bad_schedule_parameters_are_one_error_naming_the_key(bad, key):
    with pytest.raises(ValueError, match=key) as info:
        make(**bad)
    assert "\n" not in str(info.value)


def _feet(z=None, slope_deg=0.0):
    """Nominal stance feet in the body frame, heights offset by z (6,) and tilted by a slope along x."""
    p = feet_in_body(nominal_stance_q())
    p[:, 2] += p[:, 0] * math.tan(math.radians(slope_deg))
    if z is not None:
        p[:, 2] += z
    return p


def _settle(est, feet, loaded=None, n=400):
    loaded = np.ones(6, dtype=bool) if loaded is None else loaded
    for _ in range(n):
        est.update(feet, loaded, 0.0, 0.0, DT)
    return est


def test_terrain_estimate_flat_slope_and_rough():
    flat = _settle(TerrainEstimate(1.0), _feet())
    assert flat.ra_m < 1e-9 and flat.inclination_rad < 1e-9
    slope = _settle(TerrainEstimate(1.0), _feet(slope_deg=15.0))
    assert math.degrees(slope.inclination_rad) == pytest.approx(15.0, abs=1e-6)
    assert slope.ra_m < 1e-9  # a plane slope is inclination, not roughness
    rough = _settle(TerrainEstimate(1.0), _feet(z=np.array([0.01, -0.01, 0.0, 0.01, -0.01, 0.0])))
    assert rough.ra_m > 0.004
    held = TerrainEstimate(1.0)
    assert not held.update(_feet(), np.array([1, 1, 0, 0, 0, 0], dtype=bool), 0.0, 0.0, DT)


def test_rate_limit_reaches_the_bounds_in_the_predicted_time_without_jumps():
    ctrl = make()
    p = ctrl.params
    ctrl.mode, ctrl.c_n_per_m = SOFT, p.c_stiff_n_per_m
    cs = []
    for _ in range(int(10 / DT)):
        ctrl._advance_stiffness(DT)
        cs.append(ctrl.c_n_per_m)
    steps = np.abs(np.diff(np.log([p.c_stiff_n_per_m, *cs])))
    assert steps.max() <= p.soften_rate_per_s * DT * (1 + 1e-9)
    t_soft = math.log(p.c_stiff_n_per_m / p.c_soft_n_per_m) / p.soften_rate_per_s
    assert cs[int(math.ceil(t_soft / DT))] == pytest.approx(p.c_soft_n_per_m)
    assert cs[int(t_soft / DT) - 2] > p.c_soft_n_per_m * 1.01
    assert min(cs) >= p.c_soft_n_per_m


def test_hysteresis_no_chatter_between_the_thresholds():
    ctrl = make()
    p = ctrl.params
    rng = np.random.default_rng(1)
    mode, switches = STIFF, 0
    for ra in p.ra_soft_m * 1.05 + 0.4 * (p.ra_soft_m - p.ra_stiff_m) * np.sin(np.arange(500) / 3.0):
        ctrl.terrain.ra_m, ctrl.terrain.inclination_rad = float(ra), float(rng.uniform(0.0, 0.01))
        new = ctrl._next_mode(mode)
        switches += new != mode
        mode = new
    assert switches == 1 and mode == SOFT  # entered once, never left: the band stays above ra_stiff_m
    ctrl.terrain.ra_m = 0.5 * p.ra_stiff_m
    assert ctrl._next_mode(SOFT) == STIFF
    ctrl.terrain.inclination_rad = math.radians(p.incline_soft_deg + 1)
    assert ctrl._next_mode(STIFF) == SOFT


def test_stack_steps_and_reports_its_stiffness():
    ctrl = build_controller("adaptive_impedance", inclination=True, command=(0.1, 0.0, 0.0))
    q = nominal_stance_q()
    obs = Observation(0.0, q, np.zeros((6, 5)), np.zeros((6, 5)))
    ctrl.reset(obs)
    for k in range(1, 20):
        goal = ctrl.step(Observation(k * DT, q, np.zeros((6, 5)), np.zeros((6, 5))))
    assert goal.shape == (6, 5) and np.isfinite(goal).all()
    tel = ctrl.telemetry()
    assert tel["c_virt_n_per_m"] == pytest.approx(20_000.0)  # flat, level start: measured stiff, stays
    assert tel["soft_mode"] == 0.0


def test_schedule_is_stable_everywhere_least_margin_at_the_soft_end():
    p = make().params
    pts = schedule.schedule_points([p.model(c) for c in p.reachable_stiffness_n_per_m(5)], rate_hz=38.0)
    margins = [q.gain_margin for q in pts]
    assert all(q.stable for q in pts) and margins == sorted(margins)
    assert margins[0] == pytest.approx(2.33, abs=0.02) and margins[0] >= 2.0
    schedule.check_schedule(pts)
    soft = make(c_soft_n_per_m=600.0).params
    with pytest.raises(ValueError, match="600 N/m"):
        schedule.check_schedule(schedule.schedule_points([soft.model(c) for c in (600.0, 20000.0)], rate_hz=38.0))


def test_cli_refuses_a_schedule_leaving_the_stable_region(tmp_path):
    res = CliRunner().invoke(main, ["analyze", "impedance", "--controller", "adaptive_impedance",
                                    "--param", "c_soft_n_per_m=600", "--out", str(tmp_path / "a")])
    assert res.exit_code == 2
    assert "schedule leaves the stable region" in res.output and len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "a").exists()
    res = CliRunner().invoke(main, ["analyze", "impedance", "--controller", "adaptive_impedance",
                                    "--stiffness", "900", "--out", str(tmp_path / "b")])
    assert res.exit_code == 2 and "--controller" in res.output


def test_recorder_keeps_telemetry_columns_only_when_reported():
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.studies.runner import run_scenario

    adaptive = run_scenario(load_scenario("flat", ["duration_s=0.3", "controller.leg=adaptive_impedance"]))
    c = adaptive.series["c_virt_n_per_m"]
    assert len(c) == len(adaptive.series["t_s"]) and np.all(np.isfinite(c)) and np.all(c > 0)
    assert "ra_sched_m" in adaptive.series
    position = run_scenario(load_scenario("flat", ["duration_s=0.3", "controller.leg=position"]))
    assert "c_virt_n_per_m" not in position.series and "ra_sched_m" not in position.series


def test_schedule_plot_from_a_written_series(tmp_path):
    from weaver_sandbox.io.results import series_to_csv
    from weaver_sandbox.viz.schedule_plots import plot_stiffness_schedule, read_series_csv

    n = 200
    t = np.arange(n) * DT
    x = 0.1 * t
    series = {"t_s": t, "body_pos_m": np.c_[x, 0 * x, 0 * x + 0.15], "body_rpy_rad": np.zeros((n, 3)),
              "servo_power_w": np.full(n, 70.0), "c_virt_n_per_m": np.geomspace(20000.0, 1044.0, n),
              "ra_sched_m": np.linspace(0.0005, 0.01, n)}
    (tmp_path / "series.csv").write_text(series_to_csv(series, ["coxa", "coxa_t", "femur", "tibia", "tarsus"]))
    back = read_series_csv(tmp_path / "series.csv")
    assert back["body_pos_m"].shape == (n, 3) and np.allclose(back["c_virt_n_per_m"], series["c_virt_n_per_m"])
    png = plot_stiffness_schedule({"adaptive": [back], "same": [series]}, tmp_path / "s.png",
                                  bin_edges_m=np.linspace(0.0, 0.6, 7), segments={"A": (0.2, 0.4)},
                                  ra_thresholds_m=(0.001, 0.002), stiffness_bounds_n_per_m=(1044.0, 20000.0))
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_telemetry_columns_are_declared_by_the_plugin_that_makes_them():
    """The runner records the columns the stack's plug-ins declare (``TELEMETRY_COLUMNS``), not a list of its own."""
    from weaver_sandbox.core.controllers import build_stack
    from weaver_sandbox.core.controllers.protocol import telemetry_columns

    assert telemetry_columns(build_stack("adaptive_impedance", dt_s=0.01)) == ("c_virt_n_per_m", "ra_sched_m")
    assert telemetry_columns(build_stack("position", dt_s=0.01)) == ()
