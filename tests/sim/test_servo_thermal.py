"""Two-node motor thermal model: steady state, time constant, copper resistance."""

import numpy as np
import pytest

from weaver_sandbox.core.dynamixel.identified import ALPHA_CU_PER_K, MAXON_RE25_THERMAL
from weaver_sandbox.sim.servo_thermal import MotorThermal


def test_steady_state_and_cooling():
    th = MotorThermal([MAXON_RE25_THERMAL], np.array([25.0]))
    p = np.array([2.0])
    for _ in range(20000):  # 20000 s, 1 s steps: far past the 612 s motor time constant
        th.step(p, 1.0)
    w, h = th.steady_state_c(p)
    assert th.housing_c[0] == pytest.approx(h[0], abs=0.01) and h[0] == pytest.approx(25.0 + 2.0 * 14.0)
    assert th.winding_c[0] == pytest.approx(w[0], abs=0.01) and w[0] == pytest.approx(25.0 + 2.0 * 17.1)
    for _ in range(20000):
        th.step(np.zeros(1), 1.0)
    assert th.winding_c[0] == pytest.approx(25.0, abs=0.01)


def test_winding_time_constant_with_housing_held():
    th = MotorThermal([MAXON_RE25_THERMAL], np.array([25.0]))
    dt, p = 0.01, np.array([1.0])
    for _ in range(int(12.0 / dt)):  # one winding time constant
        th.step(p, dt)
    rise_wh = th.winding_c[0] - th.housing_c[0]
    assert rise_wh == pytest.approx(3.1 * (1 - np.exp(-1)), rel=0.05)  # housing barely moves in 12 s


def test_copper_resistance_rises_with_temperature():
    th = MotorThermal([MAXON_RE25_THERMAL] * 2, np.array([25.0, 25.0]))
    assert np.all(th.resistance_factor() == 1.0)
    th.winding_c[:] = [125.0, -5.0]
    np.testing.assert_allclose(th.resistance_factor(), [1 + 100 * ALPHA_CU_PER_K, 1 - 30 * ALPHA_CU_PER_K])
    assert ALPHA_CU_PER_K == 0.00393
