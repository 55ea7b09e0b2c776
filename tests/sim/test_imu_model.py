"""IMU model: sample-and-hold at its own rate, Gaussian noise, constant bias, determinism."""

import numpy as np
import pytest

from weaver_sandbox.sim.imu_model import ImuModel

RATE = np.array([0.1, -0.2, 0.3])


def true_state(t):
    """A moving body: roll, pitch and rates as functions of time."""
    return 0.2 * np.sin(t), -0.1 * t, np.array([np.cos(t), 2.0 * t, -1.0])


def run(imu, dt, t_end):
    """Call update every dt (physics steps) and return the samples seen, one per call."""
    out = []
    for k in range(int(round(t_end / dt)) + 1):
        t = k * dt
        out.append(imu.update(t, *true_state(t)))
    return out


def test_sample_and_hold_at_own_rate_independent_of_caller():
    imu = ImuModel(rate_hz=100.0, noise_std_rad=0.0, rate_noise_std_rad_s=0.0)
    samples = run(imu, 1e-3, 0.1)  # physics at 1 kHz
    indices = [s.index for s in samples]
    assert indices[:11] == [0] * 10 + [1]  # held for 10 physics steps
    assert indices[-1] == 10
    # a new sample exactly at each 10 ms instant, captured from the true value at that call
    for s in {s.index: s for s in samples}.values():
        assert s.t_s == pytest.approx(s.index / 100.0, abs=1e-12)
        roll, pitch, rate = true_state(s.t_s)
        assert (s.roll_rad, s.pitch_rad) == pytest.approx((roll, pitch))
        np.testing.assert_allclose(s.rate_rad_s, rate)
    # between samples the output is the held one, not the present truth
    held = samples[5]
    assert held.index == 0 and held.roll_rad == pytest.approx(true_state(0.0)[0])
    assert held.roll_rad != pytest.approx(true_state(5e-3)[0])


def test_slow_caller_gets_latest_sample_and_floating_time_is_tolerated():
    imu = ImuModel(rate_hz=100.0, noise_std_rad=0.0, rate_noise_std_rad_s=0.0)
    assert imu.latest is None
    t = 0.0
    for _ in range(3):  # 1/38 s control ticks skip IMU samples
        t += 1.0 / 38.0
        s = imu.update(t, *true_state(t))
        assert s.index == int(np.floor(t * 100.0 + 1e-6))
    # accumulated float time that lands a hair below an instant still takes that sample
    t_acc = sum([1e-3] * 20)  # 0.020000000000000004 or just below, depending on rounding
    imu.reset()
    assert imu.update(t_acc - 1e-12, 0.0, 0.0, np.zeros(3)).index == 2
    with pytest.raises(ValueError, match="backwards"):
        imu.update(0.0, 0.0, 0.0, np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        ImuModel(noise_std_rad=0.0, rate_noise_std_rad_s=0.0).update(0.0, 0.0, 0.0, np.zeros(2))


def test_constant_bias_without_noise():
    imu = ImuModel(noise_std_rad=0.0, rate_noise_std_rad_s=0.0, bias_rad=(0.01, -0.02),
                   rate_bias_rad_s=(0.001, 0.0, -0.003))
    for t in (0.0, 0.5, 1.0):
        s = imu.update(t, 0.3, -0.4, RATE)
        assert (s.roll_rad, s.pitch_rad) == pytest.approx((0.31, -0.42))
        np.testing.assert_allclose(s.rate_rad_s, RATE + [0.001, 0.0, -0.003])


def test_noise_statistics_and_absence_when_zero():
    imu = ImuModel(noise_std_rad=0.002, rate_noise_std_rad_s=0.005, bias_rad=(0.01, 0.0),
                   rng=np.random.default_rng(3))
    samples = [imu.update(k / 100.0, 0.0, 0.0, np.zeros(3)) for k in range(4000)]
    att = np.array([(s.roll_rad, s.pitch_rad) for s in samples])
    rates = np.array([s.rate_rad_s for s in samples])
    np.testing.assert_allclose(att.mean(axis=0), [0.01, 0.0], atol=3e-4)
    np.testing.assert_allclose(att.std(axis=0), 0.002, rtol=0.05)
    np.testing.assert_allclose(rates.std(axis=0), 0.005, rtol=0.05)
    assert abs(np.corrcoef(att[1:, 0], att[:-1, 0])[0, 1]) < 0.05  # white between samples
    quiet = ImuModel(noise_std_rad=0.0, rate_noise_std_rad_s=0.0, rng=np.random.default_rng(3))
    assert quiet.update(0.0, 0.1, 0.2, RATE).roll_rad == 0.1
    with pytest.raises(ValueError, match="Generator"):
        ImuModel()  # default noise is on, so a generator is required


def test_deterministic_per_seed_and_independent_of_physics_step():
    def samples(seed, dt):
        imu = ImuModel(noise_std_rad=0.01, rate_noise_std_rad_s=0.01, rng=np.random.default_rng(seed))
        by_index = {s.index: s for s in run(imu, dt, 0.5)}
        # true values differ between callers only by the capture time; compare the noise part
        return np.array([[s.roll_rad - true_state(s.t_s)[0], *(s.rate_rad_s - true_state(s.t_s)[2])]
                         for s in by_index.values()]), sorted(by_index)

    a, ia = samples(7, 1e-3)
    b, _ = samples(7, 1e-3)
    c, _ = samples(8, 1e-3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    # calling at 4 ms instead of 1 ms (some samples are taken late, none skipped) gives the same noise
    d, idx = samples(7, 4e-3)
    assert idx == ia
    np.testing.assert_allclose(d, a, atol=1e-12)
    # at 30 ms calls samples are skipped, but the samples that are seen carry the same noise
    e, ie = samples(7, 3e-2)
    seen = np.array(ie) < len(a)
    assert np.count_nonzero(seen) >= 15 and ie[1] == 3
    np.testing.assert_allclose(e[seen], a[np.array(ie)[seen]], atol=1e-12)


def test_rejects_bad_configuration():
    with pytest.raises(ValueError, match="rate_hz"):
        ImuModel(rate_hz=0.0, noise_std_rad=0.0, rate_noise_std_rad_s=0.0)
    with pytest.raises(ValueError, match="noise_std_rad"):
        ImuModel(noise_std_rad=float("nan"), rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="bias_rad"):
        ImuModel(noise_std_rad=0.0, rate_noise_std_rad_s=0.0, bias_rad=(0.0,))
