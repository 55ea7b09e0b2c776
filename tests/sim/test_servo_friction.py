"""Gearbox friction: bam m5/m6 budget golden values and properties, presliding stick and slide."""

import numpy as np
import pytest

from weaver_sandbox.core.dynamixel.identified import MX64_PARAMETERS, MX106_PARAMETERS
from weaver_sandbox.sim.servo_friction import FrictionBudget, PreslidingFriction

BOTH = FrictionBudget([MX64_PARAMETERS.friction, MX106_PARAMETERS.friction])


def test_budget_golden_values_at_rest_and_sliding():
    f64 = MX64_PARAMETERS.friction
    # motor holds a static 2 Nm load (tau_e = -tau_m): equal magnitudes -> no quadratic term
    tm, te = np.array([2.0, 2.0]), np.array([-2.0, -2.0])
    at_rest = BOTH.budget_nm(tm, te, np.zeros(2))
    expected64 = (f64.base_nm + 2.0 * (f64.load_motor + f64.load_external)
                  + f64.stribeck_nm + 2.0 * (f64.load_motor_stribeck + f64.load_external_stribeck))
    assert at_rest[0] == pytest.approx(expected64, rel=1e-12)
    assert at_rest[0] == pytest.approx(1.1493, abs=1e-3)
    fast = BOTH.budget_nm(tm, te, np.full(2, 50.0))
    assert fast[0] == pytest.approx(f64.base_nm + 2.0 * (f64.load_motor + f64.load_external), rel=1e-5)
    # lifting (|tau_m| > |tau_e|, opposed): the quadratic term uses the external torque
    lift = BOTH.budget_nm(np.array([3.0, 3.0]), np.array([-2.0, -2.0]), np.zeros(2))
    lift_no_quad = (f64.base_nm + abs(3.0 * f64.load_motor + 2.0 * f64.load_external) + f64.stribeck_nm
                    + abs(3.0 * f64.load_motor_stribeck + 2.0 * f64.load_external_stribeck))
    assert lift[0] == pytest.approx(lift_no_quad + f64.quad_external_per_nm * 4.0, rel=1e-12)


def test_budget_properties():
    rng = np.random.default_rng(0)
    tm, te, qd = (rng.normal(0, 3, (500, 2)) for _ in range(3))
    b = BOTH.budget_nm(tm, te, qd)
    assert np.all(b > 0)
    np.testing.assert_allclose(BOTH.budget_nm(-tm, -te, -qd), b, rtol=1e-12)  # mirror symmetry
    # grows with the motor torque, shrinks with speed (Stribeck)
    assert np.all(BOTH.budget_nm(2 * np.abs(tm), -np.abs(te), qd) >= BOTH.budget_nm(np.abs(tm), -np.abs(te), qd))
    assert np.all(BOTH.budget_nm(tm, te, 2 * qd) <= b + 1e-12)
    np.testing.assert_allclose(BOTH.stribeck_factor(np.zeros(2)), 1.0)
    assert np.all(BOTH.stribeck_factor(np.full(2, 20.0)) < 5e-3)


def test_presliding_sticks_below_the_budget_and_slides_at_it():
    armature = np.array([0.012266])
    dt = 1e-3
    for load, sticks in ((0.5, True), (1.5, False)):
        fr = PreslidingFriction(armature)
        q, qd = 0.0, np.zeros(1)
        for _ in range(3000):
            f = fr.torque_nm(qd, np.array([1.0]), dt)
            qd = qd + dt * (load + f) / armature
            q += dt * qd[0]
        if sticks:
            assert abs(qd[0]) < 1e-9 and f[0] == pytest.approx(-load, rel=1e-6)
            assert load / fr.stiffness_nm_per_rad <= q < 2 * load / fr.stiffness_nm_per_rad  # presliding
        else:
            assert f[0] == pytest.approx(-1.0, rel=1e-9) and qd[0] > 10.0


def test_presliding_friction_never_exceeds_the_budget():
    fr = PreslidingFriction(np.full(200, 0.02))
    rng = np.random.default_rng(3)
    for _ in range(50):
        budget = rng.uniform(0.0, 2.0, 200)
        f = fr.torque_nm(rng.normal(0, 2, 200), budget, 1e-3)
        assert np.all(np.abs(f) <= np.maximum(budget, 1e-9) + 1e-12)
