"""The model ``weaver analyze`` analyses, built from its options: the impedance of eq. (20) (the paper's
values filling the gaps, or every stiffness a leg plug-in's schedule reaches), the force-sensing chain,
and the limits that keep an analysis to seconds. Every option is refused in one line (exit 2) before
anything is computed, each bound with its reason."""

from __future__ import annotations

import math

from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.options import check_number, check_range

#: Relative tolerance for --mass, --stiffness and --omega0 given together (c = m omega0^2).
CONSISTENCY_RTOL = 1e-3
#: --read-delay-ticks and --delay-ticks: at most this many control ticks.
MAX_DELAY_TICKS = 20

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



def check_impedance_ranges(stiffness, omega0, damping, time_scale) -> None:
    """The bounds of the impedance's own options, shared by ``impedance`` and ``bridge``."""
    check_range("--stiffness", stiffness, STIFFNESS_RANGE_N_M, unit="N/m",
                 why="a factor 1000 either side of the paper's 1044 N/m")
    check_range("--omega0", omega0, OMEGA0_RANGE, unit="1/s", why="a factor 100 either side of the paper's 0.89 1/s")
    check_range("--damping", damping, DAMPING_RANGE,
                 why="D < 0 pumps energy into the leg; above 10 eq. 20 is a plain spring-damper")
    check_range("--time-scale", time_scale, TIME_SCALE_RANGE,
                 why="virtual seconds per real second; 1 is literal, 25 OpenSHC's")


def check_samples(models, rate: float) -> None:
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


def check_bench_times(params, t0_s, window_s) -> None:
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


def resolve_impedance(stiffness, omega0, damping, mass, time_scale):
    """Build the ImpedanceModel from the given options, the paper's values filling the gaps."""
    from weaver_sandbox.core import paper
    from weaver_sandbox.core.impedance_model import ImpedanceModel

    check_number("--stiffness", stiffness, unit="N/m")
    check_number("--omega0", omega0, unit="1/s")
    check_number("--mass", mass, unit="kg")
    check_number("--damping", damping, allow_equal=True,
                  why=" (D < 0 is negative damping: the impedance would pump energy into the leg)")
    check_number("--time-scale", time_scale)
    check_impedance_ranges(stiffness, omega0, damping, time_scale)
    d = paper.IMPEDANCE_DAMPING_RATIO if damping is None else damping
    if mass is None:
        c = paper.IMPEDANCE_STIFFNESS_N_PER_M if stiffness is None else stiffness
        w0 = paper.IMPEDANCE_OMEGA0_RAD_S if omega0 is None else omega0
    elif omega0 is None:
        c = paper.IMPEDANCE_STIFFNESS_N_PER_M if stiffness is None else stiffness
        w0 = math.sqrt(c / mass)
    elif stiffness is None:
        c, w0 = mass * omega0**2, omega0
    else:
        c, w0 = stiffness, omega0
        implied = math.sqrt(c / mass)
        if abs(implied - w0) > CONSISTENCY_RTOL * w0:
            raise UserInputError(
                f"--mass {mass:g} kg, --stiffness {c:g} N/m and --omega0 {w0:g} 1/s contradict each other: "
                f"sqrt(c/m) = {implied:.4g} 1/s; give only two of the three"
            )
    if mass is not None:  # the omega0 the mass implies must lie where --omega0 may
        lo, hi = OMEGA0_RANGE
        if not lo <= w0 <= hi:
            raise UserInputError(f"--mass {mass:g} kg gives omega0 = {w0:.4g} 1/s, outside [{lo:g}, {hi:g}] 1/s "
                                 f"(the range of --omega0; with c = {c:g} N/m the mass must be in "
                                 f"[{c / hi**2:.4g}, {c / lo**2:.4g}] kg)")
    return ImpedanceModel.from_natural(c, w0, d, time_scale)


def default_time_scale() -> float:
    from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE

    return DEFAULT_TIME_SCALE


def sensing_chain(read_delay_ticks, friction_scale, p_gain, ground_stiffness):
    """The SensingChain of the options (validated; bad values -> UserInputError)."""
    from weaver_sandbox.core.analysis.sensing import SensingChain

    if not 0 <= read_delay_ticks <= MAX_DELAY_TICKS:
        raise UserInputError(f"--read-delay-ticks must be between 0 and {MAX_DELAY_TICKS}, got {read_delay_ticks}")
    check_number("--friction-scale", friction_scale, allow_equal=True)
    check_number("--p-gain", p_gain)
    check_number("--ground-stiffness", ground_stiffness, unit="N/m")
    check_range("--friction-scale", friction_scale, FRICTION_SCALE_RANGE,
                 why="0: frictionless; BAM's identified friction varies far less than 10x")
    check_range("--p-gain", p_gain, P_GAIN_RANGE, why="the MX servos' Position P Gain register")
    check_range("--ground-stiffness", ground_stiffness, GROUND_STIFFNESS_RANGE_N_M, unit="N/m",
                 why="soft foam to steel on steel; omit it for a rigid ground")
    return SensingChain(read_delay_ticks=read_delay_ticks, friction_scale=friction_scale, p_gain=p_gain,
                        ground_stiffness_n_m=math.inf if ground_stiffness is None else ground_stiffness)


def parse_param_items(items) -> dict:
    """``KEY=VALUE`` strings -> {key: YAML-parsed value}; a malformed one is a UserInputError."""
    import yaml

    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise UserInputError(f"--param {item!r}: write KEY=VALUE, e.g. --param c_soft_n_per_m=1044")
        out[key.strip()] = yaml.safe_load(value)
    return out


def plugin_models(controller: str, items) -> list:
    """The ImpedanceModel(s) leg plug-in ``controller`` can run with ``--param`` items: every stiffness
    of its schedule (Params with ``reachable_stiffness_n_per_m`` and ``model(c)``) or its one ``model()``."""
    from weaver_sandbox.core.controllers import registry
    from weaver_sandbox.core.errors import InputError
    from weaver_sandbox.core.params import parse_params

    cls = registry.load(controller)
    if cls.kind != "leg":
        raise UserInputError(f"controller plug-in {controller!r} is a {cls.kind} plug-in, not a leg plug-in")
    given = parse_param_items(items)
    try:
        p = parse_params(cls.Params, given, owner=f"controller plug-in {controller!r}")
    except InputError as exc:  # a Params check refusing a --param value (D-163): named as the option's
        raise UserInputError(f"--param: {exc}") from None
    if hasattr(p, "reachable_stiffness_n_per_m"):
        return [p.model(float(c)) for c in p.reachable_stiffness_n_per_m()]
    if hasattr(p, "model"):
        return [p.model()]
    raise UserInputError(f"--controller {controller}: its parameters describe no impedance to analyse")
