"""``adaptive_impedance`` leg plug-in: eq. (20)/(21) with c_virt scheduled online from the terrain.

The paper's closing remark ("a high stiffness setting is desirable for flat hard terrain while a low
stiffness is desirable for uneven or soft terrain") as a controller. Every tick, from what the robot
itself measures (joint positions -> foot tips by forward kinematics, the foot-force estimate from the
currents, the IMU's roll and pitch):

* loaded feet: gait stance and estimated F_z2 above ``load_fraction`` of weight / 6;
* ground normal: the plane through the loaded feet (:func:`~weaver_sandbox.core.estimation.fit_plane`),
  turned into the gravity-aligned frame with the IMU attitude and low-passed over ``filter_tau_s``;
* inclination: angle between that normal and world up (rad);
* roughness R_a (m): the paper's centre-line average of the loaded feet's heights
  (:func:`~weaver_sandbox.core.metrics.roughness.roughness_ra_m`), measured along the filtered ground
  normal instead of world up, so that a plane slope (carried by the inclination) does not count as
  roughness; low-passed over ``filter_tau_s``.

A Schmitt trigger turns them into a mode: *soft* once R_a > ``ra_soft_m`` or the inclination >
``incline_soft_deg``; *stiff* again only once R_a < ``ra_stiff_m`` and inclination <
``incline_stiff_deg`` (hysteresis). The stiffness moves toward the mode's bound (``c_stiff_n_per_m``
or ``c_soft_n_per_m``) at a bounded logarithmic rate (``soften_rate_per_s``, ``stiffen_rate_per_s``:
|d ln c / dt| in 1/s), so every value between the bounds is reached and none is jumped to. omega0, D
(virtual clock) and the time scale are held, so m and b scale with c. The impedance itself is the
``impedance`` plug-in's (:class:`~weaver_sandbox.core.controllers.impedance.ImpedanceLegController`,
composed, its model replaced each tick). Why these choices: D-104..D-111.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from annotated_types import Ge, Gt, Interval

from weaver_sandbox.core.controllers.impedance import (
    CONSTANT_PRESTRESS,
    GravityCompensation,
    ImpedanceLegController,
    ImpedanceParams,
)
from weaver_sandbox.core.controllers.legik import Tibia
from weaver_sandbox.core.controllers.protocol import LEG, LegCommand, LegContext
from weaver_sandbox.core.estimation import LowPass, fit_plane
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, ImpedanceModel
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import TIBIA_UP, rotation_rpy
from weaver_sandbox.core.metrics.roughness import roughness_ra_m
from weaver_sandbox.core.paper import IMPEDANCE_DAMPING_RATIO, IMPEDANCE_OMEGA0_RAD_S, IMPEDANCE_STIFFNESS_N_PER_M
from weaver_sandbox.core.params import Param, check_declared
from weaver_sandbox.core.robot import N_LEGS, WeaverParams

#: Stiff bound: 4x the servo position loop's own spring along z2 at the nominal stance (4.79 kN/m at
#: P gain 850, :func:`weaver_sandbox.core.analysis.sensing.operating_point`), so the virtual spring
#: adds at most a fifth to the leg's compliance (D-106).
DEFAULT_C_STIFF_N_PER_M = 20_000.0
#: Modes of the schedule.
STIFF, SOFT = "stiff", "soft"


@dataclass(frozen=True)
class AdaptiveImpedanceParams:
    """Schedule and impedance parameters (SI units, angles in degrees; checked at load).

    * ``c_soft_n_per_m``, ``c_stiff_n_per_m`` (N/m): bounds of c_virt, soft < stiff;
    * ``ra_soft_m`` > ``ra_stiff_m`` (m): R_a above which the schedule softens / below which it may stiffen;
    * ``incline_soft_deg`` > ``incline_stiff_deg`` (deg): the same for the estimated inclination;
    * ``soften_rate_per_s``, ``stiffen_rate_per_s`` (1/s): largest |d ln c / dt| toward each bound;
    * ``filter_tau_s`` (s): low-pass time constant of the ground normal and of R_a;
    * ``load_fraction`` (-): share of weight / 6 a stance foot's F_z2 estimate needs to count as loaded;
    * ``start``: ``"measure"`` (mode from the first tick's feet), ``"stiff"`` or ``"soft"``;
    * ``omega0_rad_s``, ``damping_ratio``, ``time_scale``, ``gravity_compensation``, ``tibia``: as the
      ``impedance`` plug-in's, held over the schedule.
    """

    c_soft_n_per_m: Annotated[float, Gt(0), Param("N/m", "soft bound of c_virt")] = IMPEDANCE_STIFFNESS_N_PER_M
    c_stiff_n_per_m: Annotated[float, Gt(0), Param("N/m", "stiff bound of c_virt (> c_soft)")] = DEFAULT_C_STIFF_N_PER_M
    ra_soft_m: Annotated[float, Gt(0), Param("m", "roughness R_a above which the schedule softens")] = 0.002
    ra_stiff_m: Annotated[float, Gt(0), Param("m", "R_a below which it may stiffen (< ra_soft)")] = 0.001
    incline_soft_deg: Annotated[float, Interval(gt=0, lt=90),
                                Param("deg", "estimated inclination above which it softens")] = 10.0
    incline_stiff_deg: Annotated[float, Interval(gt=0, lt=90),
                                 Param("deg", "inclination below which it may stiffen (< incline_soft)")] = 5.0
    soften_rate_per_s: Annotated[float, Gt(0), Param("1/s", "largest |d ln c / dt| toward c_soft")] = 1.5
    stiffen_rate_per_s: Annotated[float, Gt(0), Param("1/s", "largest |d ln c / dt| toward c_stiff")] = 0.5
    filter_tau_s: Annotated[float, Gt(0), Param("s", "low-pass time constant of the ground normal and R_a")] = 1.0
    load_fraction: Annotated[float, Interval(ge=0, lt=1),
                             Param("-", "share of weight / 6 a stance foot needs to count as loaded")] = 0.25
    start: Annotated[Literal["measure", "stiff", "soft"], Param("-", "initial mode")] = "measure"
    omega0_rad_s: Annotated[float, Gt(0), Param("rad/s", "as the impedance plug-in's")] = IMPEDANCE_OMEGA0_RAD_S
    damping_ratio: Annotated[float, Ge(0), Param("-", "as the impedance plug-in's")] = IMPEDANCE_DAMPING_RATIO
    time_scale: Annotated[float, Gt(0), Param("-", "as the impedance plug-in's")] = DEFAULT_TIME_SCALE
    gravity_compensation: Annotated[GravityCompensation, Param("-", "as the impedance plug-in's")] = CONSTANT_PRESTRESS
    tibia: Tibia = TIBIA_UP

    def __post_init__(self) -> None:
        check_declared(self)
        if not 0 < self.c_soft_n_per_m < self.c_stiff_n_per_m < math.inf:
            raise ValueError(f"need 0 < c_soft_n_per_m < c_stiff_n_per_m < inf, got {self.c_soft_n_per_m} "
                             f"and {self.c_stiff_n_per_m}")
        if not 0 < self.ra_stiff_m < self.ra_soft_m:
            raise ValueError(f"need 0 < ra_stiff_m < ra_soft_m (hysteresis), got {self.ra_stiff_m} "
                             f"and {self.ra_soft_m}")
        if not 0 < self.incline_stiff_deg < self.incline_soft_deg < 90:
            raise ValueError(f"need 0 < incline_stiff_deg < incline_soft_deg < 90, got {self.incline_stiff_deg} "
                             f"and {self.incline_soft_deg}")
        self.impedance_params(self.c_stiff_n_per_m)  # omega0, D, time scale, compensation checked there

    def impedance_params(self, c_n_per_m: float) -> ImpedanceParams:
        """The fixed impedance plug-in's parameters at stiffness c (N/m)."""
        return ImpedanceParams(c_virt_n_per_m=c_n_per_m, omega0_rad_s=self.omega0_rad_s,
                               damping_ratio=self.damping_ratio, time_scale=self.time_scale,
                               gravity_compensation=self.gravity_compensation, tibia=self.tibia)

    def model(self, c_n_per_m: float) -> ImpedanceModel:
        """Eq. (20) at stiffness c (N/m), omega0, D and time scale held."""
        return ImpedanceModel.from_natural(c_n_per_m, self.omega0_rad_s, self.damping_ratio, self.time_scale)

    def reachable_stiffness_n_per_m(self, n: int = 9) -> np.ndarray:
        """(n,) stiffnesses spanning what the schedule can reach (geometric, both bounds included)."""
        return np.geomspace(self.c_soft_n_per_m, self.c_stiff_n_per_m, n)


class TerrainEstimate:
    """Filtered ground normal (gravity-aligned frame), inclination (rad) and R_a (m) from the loaded feet."""

    def __init__(self, tau_s: float):
        self.normal = LowPass(tau_s)
        self.ra = LowPass(tau_s)
        self.inclination_rad = 0.0
        self.ra_m = 0.0
        self.ra_raw_m = math.nan

    def reset(self) -> None:
        self.normal.reset()
        self.ra.reset()
        self.inclination_rad, self.ra_m, self.ra_raw_m = 0.0, 0.0, math.nan

    def update(self, feet_body_m: np.ndarray, loaded: np.ndarray, roll_rad: float, pitch_rad: float,
               dt_s: float) -> bool:
        """One tick; False (estimates held) with fewer than three loaded, non-collinear feet."""
        if loaded.sum() < 3:
            return False
        try:
            n_body, _ = fit_plane(feet_body_m, loaded)
        except ValueError:
            return False
        r_gb = rotation_rpy(roll_rad, pitch_rad, 0.0)  # body -> gravity-aligned
        n_g = self.normal.update(r_gb @ n_body, dt_s)
        n_g = n_g / np.linalg.norm(n_g)
        self.inclination_rad = math.acos(min(1.0, max(-1.0, float(n_g[2]))))
        n_b = r_gb.T @ n_g  # filtered normal in the body frame, as a roll/pitch whose third row it is
        ra = roughness_ra_m(feet_body_m[None], loaded[None], [math.atan2(n_b[1], n_b[2])],
                            [-math.asin(min(1.0, max(-1.0, float(n_b[0]))))], min_feet=3)[0]
        self.ra_raw_m = float(ra)
        self.ra_m = float(self.ra.update(ra, dt_s))
        return True


class AdaptiveImpedanceLegController:
    """The impedance plug-in with c_virt scheduled by :class:`TerrainEstimate` (module docstring)."""

    kind = LEG
    Params = AdaptiveImpedanceParams
    #: Recorded as series columns by the runner: the scheduled virtual stiffness (N/m) and the schedule's R_a (m).
    TELEMETRY_COLUMNS = ("c_virt_n_per_m", "ra_sched_m")

    def __init__(self, params: AdaptiveImpedanceParams, *, robot: WeaverParams, dt_s: float,
                 rng: np.random.Generator):
        self.params = params
        self.robot = robot
        self.inner = ImpedanceLegController(params.impedance_params(params.c_stiff_n_per_m), robot=robot,
                                            dt_s=dt_s, rng=rng)
        self.terrain = TerrainEstimate(params.filter_tau_s)
        self.mode = STIFF
        self.c_n_per_m = params.c_stiff_n_per_m
        self.n_switches = 0

    def reset(self, obs: Observation, ctx: LegContext) -> None:
        self.inner.reset(obs, ctx)
        self.terrain.reset()
        self.n_switches = 0
        p = self.params
        self.mode = SOFT if p.start == SOFT else STIFF
        if p.start == "measure":
            self.terrain.update(ctx.feet_body_m, np.ones(N_LEGS, dtype=bool), obs.imu_roll_rad,
                                obs.imu_pitch_rad, 0.0)
            self.mode = self._next_mode(STIFF)
        self.c_n_per_m = p.c_soft_n_per_m if self.mode == SOFT else p.c_stiff_n_per_m
        self.inner.model = p.model(self.c_n_per_m)

    def _next_mode(self, mode: str) -> str:
        """The Schmitt trigger on R_a and the inclination."""
        p, t = self.params, self.terrain
        incline_deg = math.degrees(t.inclination_rad)
        if t.ra_m > p.ra_soft_m or incline_deg > p.incline_soft_deg:
            return SOFT
        if t.ra_m < p.ra_stiff_m and incline_deg < p.incline_stiff_deg:
            return STIFF
        return mode

    def _advance_stiffness(self, dt_s: float) -> None:
        """c toward the mode's bound, |d ln c / dt| bounded by the mode's rate."""
        p = self.params
        target = p.c_soft_n_per_m if self.mode == SOFT else p.c_stiff_n_per_m
        rate = p.soften_rate_per_s if self.mode == SOFT else p.stiffen_rate_per_s
        step = math.log(target / self.c_n_per_m)
        limit = rate * dt_s
        self.c_n_per_m *= math.exp(max(-limit, min(limit, step)))
        self.c_n_per_m = min(p.c_stiff_n_per_m, max(p.c_soft_n_per_m, self.c_n_per_m))

    def step(self, obs: Observation, ctx: LegContext) -> LegCommand:
        out = self.inner.step(obs, ctx)
        p = self.params
        force_n = self.inner.telemetry()["foot_force_coxa_n"]
        loaded = ctx.stance & (force_n[:, 2] > p.load_fraction * self.robot.weight_n / N_LEGS)
        if self.terrain.update(ctx.feet_body_m, loaded, obs.imu_roll_rad, obs.imu_pitch_rad, ctx.dt_s):
            mode = self._next_mode(self.mode)
            self.n_switches += int(mode != self.mode)
            self.mode = mode
        self._advance_stiffness(ctx.dt_s)
        self.inner.model = p.model(self.c_n_per_m)  # used from the next tick on
        return out

    def telemetry(self) -> dict[str, np.ndarray | float]:
        out: dict[str, np.ndarray | float] = dict(self.inner.telemetry())
        out.update({"c_virt_n_per_m": self.c_n_per_m, "ra_sched_m": self.terrain.ra_m,
                    "incline_sched_rad": self.terrain.inclination_rad, "soft_mode": float(self.mode == SOFT),
                    "schedule_switches": float(self.n_switches)})
        return out
