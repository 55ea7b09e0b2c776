"""Single-servo bench: small versions of its three experiments and the CLI command."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.core.dynamixel.datasheet import MX64, MX106
from weaver_sandbox.studies import servo_bench as sb


def test_torque_speed_falls_with_load_and_sticks_before_stall():
    c = sb.torque_speed(MX64, 14.8, n_points=7, t_end_s=0.6)
    assert c.speed_rad_s[0] * sb.RPM_PER_RAD_S == pytest.approx(82.0, rel=0.03)  # datasheet 78 rpm
    assert np.all(np.diff(c.speed_rad_s) <= 1e-6)
    assert abs(c.speed_rad_s[-3]) < 0.01  # 0.72 x 13.1 Nm = 7.3 Nm (datasheet stall): not lifted, not back-driven


def test_hysteresis_lifting_needs_more_current_than_lowering():
    h = sb.hysteresis(MX106, cycles=1.0)
    lifting = h.qdot_rad_s * h.load_nm > 0
    big = np.abs(h.load_nm) > 1.0
    ratio = h.kt_current_nm / h.load_nm
    assert np.median(ratio[lifting & big]) > 1.2 and np.median(ratio[~lifting & big]) < 0.9


def test_endurance_short_run_trips_only_the_heavy_load():
    e = sb.endurance(MX64, fractions=(0.1, 1.2), t_end_s=20.0)
    assert np.isnan(e.shutdown_s[0]) and e.shutdown_s[1] < 20.0
    assert e.stall_overload_s == pytest.approx(3.0, abs=0.011)  # firmware checks every 10 ms


@pytest.mark.slow
def test_cli_writes_the_three_figures(tmp_path):
    result = CliRunner().invoke(main, ["servo-bench", "--out", str(tmp_path), "--endurance-s", "10"])
    assert result.exit_code == 0, result.output
    for name in ("servo_torque_speed.png", "servo_hysteresis.png", "servo_endurance.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["MX-64@14.8V"]["datasheet_stall_nm"] == 7.3
