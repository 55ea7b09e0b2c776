"""``weaver analyze impedance``: files, JSON figures, flags and clean rejection of bad parameters."""

import json
import math
import subprocess
import sys

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.core.analysis import continuous as co
from weaver_sandbox.core.analysis import discretisation as di
from weaver_sandbox.core.analysis import second_order as so
from weaver_sandbox.core.analysis import summary as su
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, ImpedanceModel

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PLOTS = ("bode.png", "step.png", "pzmap.png", "delay.png", "sensing.png")


def run(*args):
    return CliRunner().invoke(main, ["analyze", "impedance", *args])


def test_writes_plots_and_json_with_paper_defaults_on_the_controllers_time_base(tmp_path):
    out = tmp_path / "imp"
    res = run("--out", str(out))
    assert res.exit_code == 0, res.output
    for name in PLOTS:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC, name
    assert not list(out.glob(".*")), "temporary files left behind"
    rep = json.loads((out / "impedance.json").read_text())
    for key in ("omega0_rad_s", "damping_ratio", "static_deflection_m", "overshoot_pct", "settling_time_s",
                "bandwidth_rad_s", "discrete", "warnings"):
        assert key in rep, key
    w0 = 0.89 * DEFAULT_TIME_SCALE  # the time base the impedance controller runs on
    assert rep["parameters"]["time_scale"] == DEFAULT_TIME_SCALE
    assert rep["omega0_rad_s"] == pytest.approx(w0)
    assert rep["damping_ratio"] == pytest.approx(0.7)
    assert rep["static_deflection_m"] == pytest.approx(co.stance_load_n() / 1044.0)
    assert rep["overshoot_pct"] == pytest.approx(100 * so.second_order_overshoot(0.7), abs=1e-4)
    assert rep["settling_time_s"] == pytest.approx(so.second_order_settling_time(w0, 0.7), rel=1e-3)
    assert rep["bandwidth_rad_s"] == pytest.approx(so.second_order_bandwidth(w0, 0.7), rel=1e-6)
    assert rep["discrete"]["rate_hz"] == 38.0 and rep["discrete"]["rk4"]["stable"]
    assert "overshoot" in res.output and "22.019" in res.output  # the summary table
    # the sensing chain: the analysis chooses the time base the controller uses, with margin >= 2
    assert rep["time_base"]["chosen_time_scale"] == DEFAULT_TIME_SCALE
    assert rep["sensing"]["gain_margin"] == pytest.approx(2.33, abs=0.02) and rep["warnings"] == []
    k_servo = rep["sensing"]["operating_point"]["servo_spring_n_m"]
    assert rep["delay"][0]["ground_stiffness_n_m"] == pytest.approx(k_servo)


def test_grid_writes_table_and_heat_map(tmp_path):
    res = run("--out", str(tmp_path), "--grid")
    assert res.exit_code == 0, res.output
    lines = (tmp_path / "grid.csv").read_text().splitlines()
    assert lines[0].startswith("omega0_rad_s,damping_ratio,overshoot_pct,settling_time_s")
    assert len(lines) == 1 + len(su.GRID_OMEGA0_RAD_S) * len(su.GRID_DAMPING)
    md = (tmp_path / "grid.md").read_text().splitlines()
    assert md[0].startswith("| omega0") and len(md) == len(lines) + 1
    assert (tmp_path / "grid.png").read_bytes()[:8] == PNG_MAGIC


def test_time_scale_and_parameter_combinations(tmp_path):
    res = run("--out", str(tmp_path / "a"), "--time-scale", "25")
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "a" / "impedance.json").read_text())
    assert rep["omega0_rad_s"] == pytest.approx(22.25)
    assert rep["parameters"]["effective_mass_kg"] == pytest.approx(1044 / 0.89**2 / 625)
    res = run("--out", str(tmp_path / "b"), "--mass", "2", "--stiffness", "800", "--damping", "1", "--time-scale", "1")
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "b" / "impedance.json").read_text())
    assert rep["omega0_rad_s"] == pytest.approx(20.0)
    assert rep["overshoot_pct"] == 0.0
    res = run("--out", str(tmp_path / "c"), "--mass", "2", "--omega0", "10")  # c = m w0^2
    rep = json.loads((tmp_path / "c" / "impedance.json").read_text())
    assert rep["parameters"]["stiffness_n_m"] == pytest.approx(200.0)
    res = run("--out", str(tmp_path / "d"), "--mass", "1318.0154", "--omega0", "0.89", "--stiffness", "1044")
    assert res.exit_code == 0, res.output  # consistent triple accepted


def test_flags_an_unstable_rate(tmp_path):
    imp = ImpedanceModel.paper()
    rate = 0.8 * di.rk4_stability_limit_hz(imp)
    res = run("--out", str(tmp_path), "--rate", f"{rate:.4f}")
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "impedance.json").read_text())
    assert not rep["discrete"]["rk4"]["stable"]
    assert any(w.startswith("UNSTABLE") for w in rep["warnings"])
    assert "WARNING: UNSTABLE" in res.output
    assert (tmp_path / "step.png").exists()


def test_flags_a_distorted_rate(tmp_path):
    imp = ImpedanceModel.paper(25.0)
    rate = 0.5 * (di.rk4_stability_limit_hz(imp) + di.rk4_distortion_limit_hz(imp))
    res = run("--out", str(tmp_path), "--time-scale", "25", "--rate", f"{rate:.4f}")
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "impedance.json").read_text())
    assert any(w.startswith("DISTORTED") for w in rep["warnings"])


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--stiffness", "-5"], "--stiffness"),
        (["--stiffness", "0"], "--stiffness"),
        (["--damping", "-0.1"], "--damping"),
        (["--rate", "0"], "--rate"),
        (["--rate", "-38"], "--rate"),
        (["--omega0", "nan"], "--omega0"),
        (["--mass", "10", "--omega0", "0.89", "--stiffness", "1044"], "contradict"),
        (["--mass", "-1"], "--mass"),
        (["--time-scale", "0"], "--time-scale"),
        (["--stride-hz", "0"], "--stride-hz"),
        (["--ground-stiffness", "-1"], "--ground-stiffness"),
        (["--delay-ticks", "-1"], "--delay-ticks"),
        (["--read-delay-ticks", "-1"], "--read-delay-ticks"),
        (["--friction-scale", "-1"], "--friction-scale"),
        (["--p-gain", "0"], "--p-gain"),
    ],
)
def test_rejects_impossible_parameters(tmp_path, args, needle):
    out = tmp_path / "never"
    res = run("--out", str(out), *args)
    assert res.exit_code == 2, res.output
    message = res.output.strip()
    assert message.startswith("Error:") and needle in message
    assert "\n" not in message and "Traceback" not in message
    assert not out.exists()


def test_sensing_options_and_the_margin_warning_at_openshcs_time_base(tmp_path):
    """Time scale 25 with the chain's read delay: margin 0.36 < 2 is flagged; without the read delay and
    frictionless (only the current quantum left) the margin is 1.236 * pi / 4 = 0.971."""
    res = run("--out", str(tmp_path / "a"), "--time-scale", "25")
    rep = json.loads((tmp_path / "a" / "impedance.json").read_text())
    assert rep["sensing"]["gain_margin"] == pytest.approx(0.355, abs=0.005)
    assert any(w.startswith("MARGIN") for w in rep["warnings"]) and "WARNING: MARGIN" in res.output
    res = run("--out", str(tmp_path / "b"), "--time-scale", "25", "--read-delay-ticks", "0", "--friction-scale", "0",
              "--ground-stiffness", "20000")
    assert res.exit_code == 0, res.output
    sens = json.loads((tmp_path / "b" / "impedance.json").read_text())["sensing"]
    assert sens["operating_point"]["friction_band_n"] == 0.0
    k_s = sens["operating_point"]["servo_spring_n_m"]
    assert sens["operating_point"]["contact_stiffness_n_m"] == pytest.approx(k_s * 20000 / (k_s + 20000))
    assert sens["quantised"] == pytest.approx(sens["linear"] * math.pi / 4, rel=0.01)


def test_damping_zero_is_allowed_and_reported_as_undamped(tmp_path):
    res = run("--out", str(tmp_path), "--damping", "0", "--omega0", "5")
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "impedance.json").read_text())
    assert rep["settling_time_s"] == "inf"
    assert any(w.startswith("UNDAMPED") for w in rep["warnings"])
    assert math.isclose(rep["overshoot_pct"], 100.0, abs_tol=1e-3)


def test_help_does_not_import_heavy_modules():
    code = ("import sys; from click.testing import CliRunner; from weaver_sandbox.cli import main; "
            "r = CliRunner().invoke(main, ['analyze', '--help']); assert r.exit_code == 0, r.output; "
            "assert 'impedance' in r.output; "
            "print(sorted(m for m in ('control', 'matplotlib', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
