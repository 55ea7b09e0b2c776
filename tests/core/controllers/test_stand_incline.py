"""Standing on steep inclines: the inclination estimate (eq. 15) must represent the slope the paper stands on.

The paper (sec. IV-B) reports impedance + inclination control static stable up to 50 deg, so eq. 15
must return a 50 deg slope as 50 deg; a sanity clip of the estimate may only cut slopes no rubber foot
can stand on. Synthesised observations: body parallel to the slope, feet on the nominal stance.
"""

import numpy as np
import pytest

from weaver_sandbox.core.controllers.inclination import InclinationParams, InclinationPosture
from weaver_sandbox.core.gait import nominal_feet_body
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.robot import N_JOINTS, N_LEGS, WEAVER

DT = 1.0 / 38.0


def _converged_pitch(slope_deg: float, params: InclinationParams, seconds: float = 8.0) -> float:
    """Inclination pitch (deg) the posture uses after ``seconds`` of a body parallel to an uphill slope."""
    posture = InclinationPosture(params, robot=WEAVER, dt_s=DT, rng=np.random.default_rng(0))
    zeros = np.zeros((N_LEGS, N_JOINTS))
    feet = nominal_feet_body(WEAVER)
    stance = np.ones(N_LEGS, dtype=bool)
    obs = Observation(t_s=0.0, q_rad=zeros, current_a=zeros, torque_nm=zeros, imu_pitch_rad=-np.radians(slope_deg))
    posture.reset(obs, feet, stance)
    for _ in range(int(seconds / DT)):
        pose = posture.step(obs, feet, stance, DT)
    return float(np.degrees(pose.info["inclination_pitch_rad"]))


@pytest.mark.parametrize("slope_deg", [30.0, 45.0, 50.0, 57.0])
def test_default_estimate_follows_standable_slopes(slope_deg):
    """Up to the steepest Coulomb limit of the material table (mu_s 1.56: 57 deg) eq. 15 is not clipped."""
    assert _converged_pitch(slope_deg, InclinationParams()) == pytest.approx(-slope_deg, abs=0.5)


def test_explicit_clip_still_bounds_the_estimate():
    """A user-set clip still bounds the estimate (a guard against absurd plane fits)."""
    clipped = InclinationParams(max_inclination_rad=np.radians(30.0))
    assert _converged_pitch(50.0, clipped) == pytest.approx(-30.0, abs=0.5)
