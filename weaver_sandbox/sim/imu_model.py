"""IMU model: roll, pitch and body angular rates at the IMU's own rate, with noise and constant bias.

Numpy only. Weaver carries a Microstrain 3DM-GX3 at 100 Hz (paper, table III). The model samples the
true attitude and rate on its own clock, sample k at t = k / rate_hz, independent of the physics and
control rates, and holds each sample until the next one (sample-and-hold). A sample is taken at the
first :meth:`ImuModel.update` call at or after its instant, from the true values passed to that call,
so with a physics step dt the sample lags its instant by less than dt.

Noise: each sample gets independent Gaussian noise, ``noise_std_rad`` on roll and pitch and
``rate_noise_std_rad_s`` on each rate axis, plus constant biases. The noise of sample k depends only on
the seed and k: samples that fall between two update calls still draw (and discard) their noise, so
the sequence does not change with the caller's step size.

ASSUMPTION (defaults, order of magnitude of a 3DM-GX3-class AHRS, not fitted): roll/pitch noise
0.1 deg (1.7e-3 rad) standard deviation, rate noise 0.2 deg/s (3.5e-3 rad/s), no bias. The AHRS's
internal filter dynamics (lag, vibration sensitivity) are not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: Default roll/pitch noise standard deviation, rad (0.1 deg).
DEFAULT_ATTITUDE_NOISE_RAD = 0.1 * math.pi / 180.0
#: Default body-rate noise standard deviation, rad/s (0.2 deg/s).
DEFAULT_RATE_NOISE_RAD_S = 0.2 * math.pi / 180.0
#: Tolerance on sample instants, s (absorbs float error of accumulated physics time).
_TIME_EPS_S = 1e-9


@dataclass(frozen=True)
class ImuSample:
    """One IMU output: attitude of body frame 1 relative to world 0 and body rates about x1, y1, z1."""

    index: int  #: sample number k, taken for the instant k / rate_hz
    t_s: float  #: time at which the true values were captured, s
    roll_rad: float
    pitch_rad: float
    rate_rad_s: np.ndarray = field(repr=False)  #: (3,) rad/s, read-only


def _non_negative(value: float, name: str) -> float:
    value = float(value)
    if not (value >= 0.0 and math.isfinite(value)):
        raise ValueError(f"{name}: must be finite and >= 0, got {value}")
    return value


class ImuModel:
    """Sample-and-hold IMU with Gaussian noise and constant bias.

    Args:
        rate_hz: output rate, Hz (> 0).
        noise_std_rad: roll and pitch noise standard deviation, rad.
        rate_noise_std_rad_s: body-rate noise standard deviation per axis, rad/s.
        bias_rad: constant (roll, pitch) bias, rad.
        rng: generator for the noise; required when any noise is > 0 (no global RNG).
        rate_bias_rad_s: constant bias of the three body rates, rad/s.
    """

    def __init__(
        self,
        rate_hz: float = 100.0,
        noise_std_rad: float = DEFAULT_ATTITUDE_NOISE_RAD,
        rate_noise_std_rad_s: float = DEFAULT_RATE_NOISE_RAD_S,
        bias_rad: tuple[float, float] = (0.0, 0.0),
        rng: np.random.Generator | None = None,
        *,
        rate_bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        rate_hz = float(rate_hz)
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)):
            raise ValueError(f"rate_hz: must be finite and > 0, got {rate_hz}")
        self.rate_hz = rate_hz
        self.noise_std_rad = _non_negative(noise_std_rad, "noise_std_rad")
        self.rate_noise_std_rad_s = _non_negative(rate_noise_std_rad_s, "rate_noise_std_rad_s")
        self.bias_rad = self._vector(bias_rad, 2, "bias_rad")
        self.rate_bias_rad_s = self._vector(rate_bias_rad_s, 3, "rate_bias_rad_s")
        self._noisy = self.noise_std_rad > 0.0 or self.rate_noise_std_rad_s > 0.0
        if self._noisy and rng is None:
            raise ValueError("IMU noise > 0 needs an explicit numpy.random.Generator (rng)")
        self.rng = rng
        # scales of the 5 noise draws per sample: roll, pitch, rate x, y, z
        self._noise_scale = np.array([self.noise_std_rad] * 2 + [self.rate_noise_std_rad_s] * 3)
        self.reset()

    def reset(self) -> None:
        """Forget all samples; the next update takes sample 0 (the generator is not rewound)."""
        self._n_taken = 0
        self._last_t_s = -math.inf
        self._sample: ImuSample | None = None

    @property
    def period_s(self) -> float:
        """Sample period, s."""
        return 1.0 / self.rate_hz

    @property
    def latest(self) -> ImuSample | None:
        """The sample being held, or None before the first update."""
        return self._sample

    def update(self, t_s: float, roll_rad: float, pitch_rad: float, rate_rad_s: np.ndarray) -> ImuSample:
        """Advance the IMU clock to ``t_s`` (s, non-decreasing) and return the sample held at ``t_s``.

        ``roll_rad``, ``pitch_rad``, ``rate_rad_s`` (3,) are the true values at ``t_s``; a new sample
        is taken from them when a sample instant k / rate_hz has been reached since the last sample.
        """
        t_s = float(t_s)
        if not math.isfinite(t_s) or t_s < 0.0:
            raise ValueError(f"t_s: must be finite and >= 0, got {t_s}")
        if t_s < self._last_t_s:
            raise ValueError(f"t_s went backwards: {t_s} < {self._last_t_s} (call reset() for a new run)")
        self._last_t_s = t_s
        n_due = math.floor(t_s * self.rate_hz + _TIME_EPS_S * self.rate_hz) + 1  # samples due by t_s
        if n_due > self._n_taken:
            self._sample = self._take(n_due - 1, t_s, roll_rad, pitch_rad, rate_rad_s, n_due - self._n_taken)
            self._n_taken = n_due
        assert self._sample is not None
        return self._sample

    def _take(self, index: int, t_s: float, roll: float, pitch: float, rate: np.ndarray, n_draws: int) -> ImuSample:
        """Build sample ``index``; draws noise for ``n_draws`` samples and keeps the last."""
        rate = np.asarray(rate, dtype=float)
        if rate.shape != (3,):
            raise ValueError(f"rate_rad_s: expected shape (3,), got {rate.shape}")
        values = np.array([roll, pitch, *rate], dtype=float)
        values[:2] += self.bias_rad
        values[2:] += self.rate_bias_rad_s
        if self._noisy and self.rng is not None:  # __init__ refuses noise without an rng
            noise = self.rng.standard_normal((n_draws, 5))[-1]
            values += noise * self._noise_scale
        rate_out = values[2:].copy()
        rate_out.flags.writeable = False
        return ImuSample(index=index, t_s=t_s, roll_rad=float(values[0]), pitch_rad=float(values[1]),
                         rate_rad_s=rate_out)

    @staticmethod
    def _vector(value: tuple[float, ...], n: int, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: expected {n} finite values, got {value!r}")
        return arr
