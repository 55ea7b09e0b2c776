"""The bounds of ``weaver analyze``'s options and their checks: every value is analysed in seconds or
refused in one line (exit 2), before anything is computed."""

from __future__ import annotations

import math

from weaver_sandbox.cli.common import UserInputError

# Bounds of the options, so that every value is analysed in seconds or refused in one line (exit 2). Each
# range holds the paper's and the servos' values with a wide margin; outside it eq. (20) as a model of a
# leg, or the numerics, break down (the reason is in each message).
#: --stiffness (N/m): a factor ~1000 either side of the paper's 1044 N/m. At one stance leg's load (~23 N)
#: 1 N/m is a 23 m deflection and 1e6 N/m 23 um, far stiffer than the servo spring it sits behind.
STIFFNESS_RANGE_N_M = (1.0, 1e6)
#: --omega0 (1/s, virtual clock), also the sqrt(c/m) that --mass implies: a factor ~100 either side of
#: the paper's 0.89 1/s.
OMEGA0_RANGE = (1e-2, 1e2)
#: --damping D: 0 (undamped) to 10. Above ~10 the slow pole omega0/(2 D) makes eq. (20) a plain
#: spring-damper whose virtual mass no longer matters, and the response horizon (20 time constants of
#: that pole) grows as D.
DAMPING_RANGE = (0.0, 10.0)
#: --time-scale: 0.1 to 100 virtual seconds per real second (1: the literal reading, 25: OpenSHC's).
TIME_SCALE_RANGE = (0.1, 100.0)
#: --rate (Hz): one RK4 step per control tick between 0.1 Hz (below the 0.33 Hz where RK4 turns
#: unstable on the paper's impedance at time scale 1, so unstable rates can still be studied) and 1 kHz
#: (more than a Dynamixel bus of 18 servos can run; the real rate is 38 Hz).
RATE_RANGE_HZ = (0.1, 1000.0)
#: The discrete step response is computed tick by tick over 20 time constants of the slowest pole:
#: rate x horizon samples, at most this many (the defaults need ~400; 1e6 would take minutes).
MAX_STEP_SAMPLES = 200_000
#: --stride-hz: a walking hexapod's stride frequency (default 1 Hz); the gait's harmonics go up to 7x.
STRIDE_RANGE_HZ = (0.01, 10.0)
#: --ground-stiffness (N/m): from soft foam (1e2) to steel on steel (1e9); omitted: rigid.
GROUND_STIFFNESS_RANGE_N_M = (1e2, 1e9)
#: --p-gain: the range of the MX (2.0) Position P Gain register (control table, address 84: 0..16383).
P_GAIN_RANGE = (1.0, 16383.0)
#: --friction-scale: 0 (frictionless) to 10x BAM's identified gearbox friction (its spread is far smaller).
FRICTION_SCALE_RANGE = (0.0, 10.0)
#: bridge --t0 and --window (s, simulated): the bench's impedance settles in ~2 s at the defaults (auto
#: t0 4.3 s, window 6.4 s); the caps are the automatic times of D = 0 (20 s, 30 s), and keep a run under
#: a minute or so (the bench simulates at about real time).
MAX_T0_S = 20.0
MAX_WINDOW_S = 30.0


def _check_number(name: str, value: float | None, *, minimum: float = 0.0, allow_equal: bool = False,
                  unit: str = "", why: str = "") -> None:
    """Raise UserInputError unless value is finite and > minimum (>= with allow_equal)."""
    if value is None:
        return
    ok = math.isfinite(value) and (value >= minimum if allow_equal else value > minimum)
    if not ok:
        rel = ">=" if allow_equal else ">"
        unit_text = f" {unit}" if unit else ""
        raise UserInputError(f"{name} must be a finite number {rel} {minimum:g}{unit_text}, got {value:g}{why}")


def _check_range(name: str, value: float | None, bounds: tuple[float, float], *, unit: str = "", why: str = "",
                 open_low: bool = False) -> None:
    """Raise UserInputError unless value is finite and within bounds (lower bound excluded with open_low)."""
    if value is None:
        return
    lo, hi = bounds
    ok = math.isfinite(value) and (value > lo if open_low else value >= lo) and value <= hi
    if not ok:
        unit_text = f" {unit}" if unit else ""
        low = "(" if open_low else "["
        raise UserInputError(f"{name} must be in {low}{lo:g}, {hi:g}]{unit_text}, got {value:g}"
                             f"{f' ({why})' if why else ''}")


def _check_impedance_ranges(stiffness, omega0, damping, time_scale) -> None:
    """The bounds of the impedance's own options, shared by ``impedance`` and ``bridge``."""
    _check_range("--stiffness", stiffness, STIFFNESS_RANGE_N_M, unit="N/m",
                 why="a factor 1000 either side of the paper's 1044 N/m")
    _check_range("--omega0", omega0, OMEGA0_RANGE, unit="1/s", why="a factor 100 either side of the paper's 0.89 1/s")
    _check_range("--damping", damping, DAMPING_RANGE,
                 why="D < 0 pumps energy into the leg; above 10 eq. 20 is a plain spring-damper")
    _check_range("--time-scale", time_scale, TIME_SCALE_RANGE,
                 why="virtual seconds per real second; 1 is literal, 25 OpenSHC's")


def _check_samples(models, rate: float) -> None:
    """Refuse an impedance whose discrete step response at ``rate`` would need more than MAX_STEP_SAMPLES ticks."""
    from weaver_sandbox.core.analysis.continuous import response_horizon_s

    for imp in models:
        horizon = response_horizon_s(imp)
        if not horizon * rate <= MAX_STEP_SAMPLES:
            raise UserInputError(
                f"--rate {rate:g} Hz x the response horizon {horizon:.4g} s (20 time constants of the slowest pole, "
                f"omega0 {imp.omega0_effective_rad_s:.3g} rad/s in real time, D {imp.damping_ratio:.3g}) is "
                f"{horizon * rate:.3g} ticks, more than {MAX_STEP_SAMPLES:g}: choose a lower rate, a faster "
                "impedance (--omega0, --time-scale) or less damping")


def _check_bench_times(params, t0_s, window_s) -> None:
    """Refuse an impedance so slow that the automatic t0 or window (from its settling time) exceeds the caps."""
    from weaver_sandbox.core.errors import InputError
    from weaver_sandbox.studies.bridge import bench

    try:
        model = params.model()
    except (InputError, ArithmeticError) as exc:  # the scenario's values refused, or overflowing: named here
        raise UserInputError(f"the bench's impedance: {exc}") from None
    auto_t0, auto_window = bench.auto_times(model)
    for option, given, auto, cap in (("--t0", t0_s, auto_t0, MAX_T0_S), ("--window", window_s, auto_window,
                                                                         MAX_WINDOW_S)):
        if given is None and not auto <= cap:
            raise UserInputError(
                f"{option}: the automatic {auto:.4g} s (from the impedance's settling time, omega0 "
                f"{model.omega0_effective_rad_s:.3g} rad/s in real time, D {model.damping_ratio:.3g}) exceeds "
                f"{cap:g} s of simulated time; choose a faster impedance or give {option} (at most {cap:g} s)")
