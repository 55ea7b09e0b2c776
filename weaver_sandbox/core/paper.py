"""Every number the paper publishes (Bjelonic, Kottege, Beckerle, IROS 2016), in one place.

Results (tables IV and V, incline limits, testbed) are the held-out validation: they are only ever
shown beside the sandbox's numbers, never used to set a parameter. Gains and rates are the paper's
specification and are the defaults of the plug-ins that implement them. Units are in the names;
``(mean, std)`` pairs are over the paper's repetitions.
"""

from __future__ import annotations

from typing import TypedDict

#: Labels of the paper's two controller sets, as the sandbox names its stacks.
POSITION = "position"
IMPEDANCE_INCLINATION = "impedance + inclination"

# --- specification (section III) -------------------------------------------------------------------
MASS_KG = 7.03
SUPPLY_VOLTAGE_V = 14.8
SERVO_BUS_RATE_HZ = 38.0
IMU_RATE_HZ = 100.0
#: Eq. 3's current-to-torque constants as printed (per unit of a normalised current): MX-64, MX-106.
K_C_MX64 = 16.06
K_C_MX106 = 22.22
#: Virtual impedance of eq. 20 (section IV-B).
IMPEDANCE_STIFFNESS_N_PER_M = 1044.0
IMPEDANCE_OMEGA0_RAD_S = 0.89
IMPEDANCE_DAMPING_RATIO = 0.7
#: Inclination control gains of eqs. 16 and 18.
INCLINATION_K_1 = 0.35
INCLINATION_K_2 = 0.75

# --- results (section IV) --------------------------------------------------------------------------
#: Table IV, flat terrain, 3 runs each: (mean, std).
TABLE_IV = {
    POSITION: {"mean_power_w": (124.2, 8.5), "mean_velocity_mps": (0.119, 0.0051), "cot": (15.2, 1.25)},
    IMPEDANCE_INCLINATION: {"mean_power_w": (132.4, 9.5), "mean_velocity_mps": (0.103, 0.0035),
                            "cot": (18.1, 1.61)},
}
TABLE_IV_RUNS = 3
#: Table V, CoT walking up an incline (deg -> controller -> (mean, std)); None: "not possible".
TABLE_V: dict[float, dict[str, tuple[float, float] | None]] = {
    10.0: {POSITION: (30.36, 3.74), IMPEDANCE_INCLINATION: (25.0, 2.0)},
    20.0: {POSITION: (301.9, 148.35), IMPEDANCE_INCLINATION: (45.0, 8.77)},
    30.0: {POSITION: None, IMPEDANCE_INCLINATION: (156.5, 39.56)},
}
COT_REDUCTION_20DEG_PCT = 85.1
#: Incline limits (deg): walking up, and statically stable standing.
LIMITS_DEG = {POSITION: {"walk": 20.0, "static": 30.0}, IMPEDANCE_INCLINATION: {"walk": 30.0, "static": 50.0}}
#: The multi-terrain testbed: segment heights as % of the body height, variance reductions, runs.
TESTBED_SEGMENT_HEIGHT_PCT = {"A": 113.0, "B": 28.0, "C": 11.0, "D": 72.0}


class SegmentVariance(TypedDict):
    """Variance reductions of body roll and pitch, impedance vs position control, in one segment (%)."""

    s_roll_pct: float
    s_pitch_pct: float


#: The testbed results: per segment ("A", "B-D") the variance reductions, the CoT reduction in A (%),
#: and the number of runs of each controller set.
Testbed = TypedDict("Testbed", {"A": SegmentVariance, "B-D": SegmentVariance, "cot_reduction_A_pct": float,
                                "impedance_runs": int, "position_runs": int})
TESTBED: Testbed = {"A": {"s_roll_pct": 58.51, "s_pitch_pct": 63.66},
                    "B-D": {"s_roll_pct": 88.01, "s_pitch_pct": 73.86},
                    "cot_reduction_A_pct": 54.3, "impedance_runs": 15, "position_runs": 2}
