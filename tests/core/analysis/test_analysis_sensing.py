"""The force-sensing chain of the contact loop (core/analysis/sensing.py) and the time-base choice."""

import dataclasses
import math

import numpy as np
import pytest

from weaver_sandbox.core.analysis import contact_loop as cl
from weaver_sandbox.core.analysis import sensing as se
from weaver_sandbox.core.analysis import time_base as tb
from weaver_sandbox.core.analysis.continuous import stance_load_n
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, ImpedanceModel

LOAD_N = stance_load_n()  # robot weight / 3 = 22.99 N


def test_bam_friction_budget_at_rest_golden():
    """Holding 1 N m at rest: base + Stribeck + (mu_m + mu_e + their Stribeck parts) * 1 N m (arXiv 2410.08650)."""
    assert se.BAM_MX64_M6.at_rest_nm(1.0) == pytest.approx(6.2e-07 + 0.12270 + 0.31147 + 2e-08 + 0.18774 + 0.014066)
    assert se.BAM_MX64_M6.at_rest_nm(-1.0) == pytest.approx(0.635977, abs=1e-6)
    assert se.BAM_MX106_M5.at_rest_nm(1.0) == pytest.approx(0.632846, abs=1e-6)
    assert se.BAM_MX106_M5.at_rest_nm(0.0) == pytest.approx(0.12243, abs=1e-6)


def test_operating_point_golden():
    """Nominal stance, W/3 on the foot: servo spring 4792 N/m (P 850: 35.7 / 48.9 N m/rad per joint), femur
    2.60 N m and tibia 1.70 N m, a current quantum of 0.075 N and a friction band of +-13.5 N (59 % of the load)."""
    op = se.operating_point(se.SensingChain(), LOAD_N)
    np.testing.assert_allclose(se.joint_spring_nm_per_rad(850.0), [35.71, 48.92, 48.92, 35.71, 35.71], atol=0.01)
    assert op.servo_spring_n_m == pytest.approx(4791.7, abs=0.5)
    assert op.contact_stiffness_n_m == op.servo_spring_n_m  # rigid ground
    assert np.abs(op.joint_torque_nm) == pytest.approx([0.0, 0.0, 2.598, 1.701, 0.0], abs=1e-3)
    assert op.force_quantum_n == pytest.approx(0.0745, abs=1e-4)
    assert op.friction_band_n == pytest.approx(13.53, abs=0.01)
    soft = se.operating_point(se.SensingChain(ground_stiffness_n_m=5000.0, friction_scale=0.5), LOAD_N)
    k = op.servo_spring_n_m
    assert soft.contact_stiffness_n_m == pytest.approx(k * 5000.0 / (k + 5000.0))
    assert soft.friction_band_n == pytest.approx(0.5 * op.friction_band_n)
    with pytest.raises(ValueError, match="read_delay_ticks"):
        se.SensingChain(read_delay_ticks=-1)
    with pytest.raises(ValueError, match="friction_scale"):
        se.SensingChain(friction_scale=-0.1)


def test_describing_function_of_the_quantum_and_of_the_friction():
    """Rigid ground: N = K_s far above the quantum and 4/pi K_s at A = q / (sqrt 2 K_s). Soft ground with
    friction: a stuck gearbox (A << band) shows the servo spring alone, a sliding one the series springs, and
    in between the estimate leads the motion (Im N > 0: the friction dissipates)."""
    chain = se.SensingChain()
    op = se.operating_point(chain, LOAD_N)
    k, q = op.servo_spring_n_m, op.force_quantum_n
    n = se.describing_function(op, chain, [1e3 * q / k, q / (math.sqrt(2.0) * k)], n=4096)
    assert n[0] == pytest.approx(k, rel=2e-3)
    assert abs(n[1]) == pytest.approx(4.0 / math.pi * k, rel=5e-3)
    soft = se.SensingChain(ground_stiffness_n_m=5000.0)
    sop = dataclasses.replace(se.operating_point(soft, LOAD_N), force_quantum_n=0.0)
    band_m = sop.friction_band_n / sop.contact_stiffness_n_m
    small, mid, large = se.describing_function(sop, soft, [1e-3 * band_m, 2.0 * band_m, 1e4 * band_m])
    assert small == pytest.approx(k, rel=1e-9)
    assert large.real == pytest.approx(sop.contact_stiffness_n_m, rel=2e-3)
    assert mid.imag > 0.05 * abs(mid) and sop.contact_stiffness_n_m < abs(mid) < k


def test_linear_sensing_margin_equals_the_delay_analysis():
    """Frictionless, no quantum: the chain's margin is delay_analysis' with the read delay as estimation delay."""
    imp = ImpedanceModel.paper(3.0)
    chain = se.SensingChain(friction_scale=0.0, current_unit_a=0.0)
    res = cl.sensing_analysis(imp, 38.0, chain, LOAD_N)
    k = res.operating_point.servo_spring_n_m
    assert res.linear == pytest.approx(cl.delay_analysis(imp, 38.0, 1, k).gain_margin, rel=1e-3)
    assert res.linear_no_delay == pytest.approx(cl.delay_analysis(imp, 38.0, 0, k).gain_margin, rel=1e-3)
    assert res.gain_margin == pytest.approx(res.linear, rel=1e-9)


def test_friction_makes_a_soft_contact_as_stiff_as_the_servo_spring():
    """The stuck gearbox is the worst case: with friction, a 5 kN/m ground has the rigid ground's margin."""
    imp = ImpedanceModel.paper(3.0)
    rigid = cl.sensing_analysis(imp, 38.0, se.SensingChain(), LOAD_N)
    soft = cl.sensing_analysis(imp, 38.0, se.SensingChain(ground_stiffness_n_m=5000.0), LOAD_N)
    assert soft.linear > 1.9 * rigid.linear  # frictionless, the soft ground would halve the loop gain
    assert soft.friction == pytest.approx(rigid.linear, rel=1e-3)
    assert soft.gain_margin == pytest.approx(rigid.gain_margin, rel=1e-2)


def test_the_default_time_base_is_the_analysis_choice():
    """Margins (whole chain) at the defaults: 6.8 at the literal 1, 2.33 at 3, 1.76 at 4, 0.36 at OpenSHC's 25."""
    rows = tb.time_base_table(ImpedanceModel.paper(), 38.0, se.SensingChain(), LOAD_N)
    margins = {r.time_scale: r.sensing.gain_margin for r in rows}
    assert margins[1.0] == pytest.approx(6.83, abs=0.05)
    assert margins[3.0] == pytest.approx(2.33, abs=0.02) and margins[4.0] == pytest.approx(1.76, abs=0.02)
    assert margins[25.0] == pytest.approx(0.355, abs=0.005)
    assert all(a > b for a, b in zip(list(margins.values()), list(margins.values())[1:], strict=False))
    assert tb.choose_time_scale(rows) == DEFAULT_TIME_SCALE == 3.0
    assert tb.choose_time_scale(rows, min_margin=100.0) is None
    settle = {r.time_scale: r.settling_time_s for r in rows}
    assert settle[3.0] == pytest.approx(settle[1.0] / 3.0, rel=1e-2)  # the time stretch only rescales time
