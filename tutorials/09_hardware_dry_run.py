# %% [markdown]
# # Tutorial 09 -- a hardware dry run: the real dynamixel-sdk code path, without a robot
#
# What you learn:
#   1. the servo emulator: 30 emulated MX-64/MX-106 servos answering Protocol 2.0 on a pseudo-terminal,
#      so dynamixel-sdk talks to them exactly as to a USB2Dynamixel adapter;
#   2. the adapter's start-up: ping, model, error, temperature and voltage checks, goal = present
#      position, then torque (no jump);
#   3. ``dry_run=True``: everything is read, the goals are computed and guarded, nothing is sent;
#   4. a fault: one servo stops answering, the adapter tolerates it for the comm window, then stops
#      into the safe state (hold), and torque goes off on exit -- and says which servos confirmed it;
#   5. the physics-backed bus: the 30 servos of a running PyBullet simulation of slope_20 behind the
#      pty (gravity, contacts, the servo model), driven by the impedance + inclination stack through
#      dynamixel-sdk; the same climb run directly in simulation; the difference is the bus.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/09_hardware_dry_run.py --out results/tutorial_09   (two PNGs)
#       add --quick for a first look: every step, shorter runs (what the tests run; the numbers then mean little)
# The same from a shell, with two terminals:
#       weaver hardware emulate --physics slope_20 --link /tmp/link.bin     # prints the port, e.g. /dev/pts/3
#       weaver hardware run --controller impedance --inclination --port /dev/pts/3 --config with_link_imu.yaml \
#           --sim-clock /tmp/link.bin      # on simulated time: slow motion if the simulation is slower than real time
#   where with_link_imu.yaml holds
#       imu: {plugin: "weaver_sandbox.hardware.emulator.link:LinkImu", options: {path: /tmp/link.bin}}
# ```

# %%
import argparse
from dataclasses import dataclass
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from weaver_sandbox.config.hardware import load_hardware_config  # noqa: E402
from weaver_sandbox.config.scenario import load_scenario  # noqa: E402
from weaver_sandbox.core.kinematics import nominal_stance_q  # noqa: E402
from weaver_sandbox.core.robot import JOINT_NAMES  # noqa: E402
from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind  # noqa: E402
from weaver_sandbox.hardware.emulator.server import ServoBusEmulator  # noqa: E402
from weaver_sandbox.hardware.loop import StanceRamp, run_loop  # noqa: E402
from weaver_sandbox.hardware.robot import DynamixelRobot  # noqa: E402
from weaver_sandbox.studies.bus_comparison import (  # noqa: E402
    compare,
    run_direct,
    run_through_bus,
)
from weaver_sandbox.viz.bus_comparison import plot_comparison  # noqa: E402

OUT_DIR = "results/tutorial_09"


# %%
@dataclass(frozen=True)
class Scope:
    """How long each part runs, in s: the stance ramp and the length of the dry run and the fault run (wall clock,
    the bus is paced by it), and the physics run's stance ramp and whole length (simulated time). FULL is the
    tutorial; QUICK (--quick) runs every step shorter (the fault still strikes 0.5 s into a 2 s run)."""

    stand_s: float = 2.0
    dry_run_s: float = 1.0
    fault_run_s: float = 3.0
    ramp_s: float = 1.0  # physics run: stance ramp, then walking (s of simulated time)
    walk_s: float = 7.0


FULL = Scope()
QUICK = Scope(stand_s=1.0, dry_run_s=0.5, fault_run_s=2.0, walk_s=4.0)


# %%
def dry_run(cfg, scope):
    """3. Read and guard, send nothing: the emulator's goal log stays empty, torque stays off."""
    robot = DynamixelRobot(cfg, dry_run=True)
    with robot:
        run_loop(robot, StanceRamp(nominal_stance_q(), ramp_s=scope.stand_s), duration_s=scope.dry_run_s)
        ticks = robot.would_send[-1][1]
    print(f"dry run: {len(robot.would_send)} goal sets computed, e.g. front_left joints {ticks[0].tolist()} ticks")


# %%
def fault_run(cfg, emu, scope):
    """5. Servo 24 goes silent after 0.5 s: bounded retries, then a safe stop (hold), torque off on exit."""
    with DynamixelRobot(cfg) as robot:  # injected once running: start-up may take long on a loaded machine
        emu.inject(Fault(FaultKind.NO_REPLY, 24, after_s=0.5))
        result = run_loop(robot, StanceRamp(nominal_stance_q(), ramp_s=scope.stand_s), duration_s=scope.fault_run_s)
        holding = robot.holding
    emu.clear_faults()
    torque = any(s.torque_enabled for s in emu.snapshot().values())
    print(f"fault run: stopped after {len(result.t_s)} ticks: {result.stop_reason}")
    print(f"           holding until exit: {holding}; torque on after exit: {torque}")
    # the silent servo executes the torque-off but cannot confirm it: the report says so
    print(f"           {robot.torque_report.summary()}")


# %%
def plot_currents(direct, bus, out):
    """What the adapter read through dynamixel-sdk: femur currents carry the robot's weight and the steps."""
    fig, ax = plt.subplots(figsize=(9, 3.5))
    leg, joint = 0, JOINT_NAMES.index("femur")
    ax.plot(direct.series["t_s"], direct.series["current_a"][:, leg, joint], label="direct simulation")
    ax.plot(bus.adapter["t_s"], bus.adapter["current_a"][:, leg, joint], "--",
            label="read by the adapter through the bus")
    ax.set(xlabel="time (s)", ylabel="current (A)", title="front-left femur: Present Current, gravity and contacts")
    ax.legend()
    fig.tight_layout()
    show(fig, out / "bus_currents.png", dpi=120)


# %%
def physics_run(out, scope):
    """5. slope_20 (its run-up shortened to 0.2 m) for scope.walk_s: directly in simulation, then through the bus."""
    overrides = ["terrain.run_up_m=0.2"]
    direct = run_direct(load_scenario("slope_20", overrides), scope.walk_s, 0.1, scope.ramp_s)
    bus = run_through_bus("slope_20", overrides, scope.walk_s, 0.1, scope.ramp_s)
    summary = compare(direct, bus, walk_from_s=scope.ramp_s)
    d, b = summary["direct"], summary["bus"]
    print(f"physics bus: {bus.bus_summary}")
    print(f"             simulation ran at {b['real_time_factor']:.2f} x real time behind the bus")
    for name, r in (("direct", d), ("bus", b)):
        print(f"{name:>8}: rise {100 * r['rise_m']:5.1f} cm, forward {100 * r['distance_m']:5.1f} cm, "
              f"CoT {r['cot']:5.1f}, joint tracking RMS {r['tracking_rms_deg']:.2f} deg")
    print(f"          bus / direct rise {summary['rise_ratio']:.2f}, largest body path gap "
          f"{100 * summary['max_path_gap_m']:.1f} cm")
    show(plot_comparison(direct, bus, summary), out / "bus_vs_simulation.png")
    plot_currents(direct, bus, out)


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--quick"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 09 -- a hardware dry run: the real dynamixel-sdk code path")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs (default %(default)s)")
parser.add_argument("--quick", action="store_true",
                    help="every step with shorter runs, in about two thirds of the time (what the test suite "
                         "runs); the numbers then mean little")
args = tutorial_args(parser, ARGV)
scope = QUICK if args.quick else FULL
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1.-4. The emulated bus: start-up, a dry run, a fault
# The emulated robot lies with every joint near 0 (not exactly: a jump at start-up would show). The config is
# the real robot's, pointed at the pty; latency_timer_ms: the emulator answers within a millisecond or two,
# like a USB adapter set to a low latency (4 ms leaves room for a busy machine; the physics run below keeps
# the real robot's default of 16 ms).

# %%
start_q = np.random.default_rng(0).uniform(-0.05, 0.05, (6, 5))
with ServoBusEmulator.from_config(load_hardware_config(), initial_q_rad=start_q) as emu:
    print(f"emulator on {emu.port}")
    cfg = load_hardware_config(port=emu.port, latency_timer_ms=4.0)
    dry_run(cfg, scope)
    assert not emu.goal_log(), "a dry run must not send goals"
    fault_run(cfg, emu, scope)

# %% [markdown]
# ## 5. The physics-backed bus against the direct simulation

# %%
physics_run(out, scope)
print(f"wrote {len(list(out.glob('*.png')))} PNGs to {out}")

# %% [markdown]
# ## Exercise
# a) Inject Fault(FaultKind.HW_ERROR, 13, 32) (overload) in fault_run instead of the silent servo.
#    Which exception ends the run, what does its message say, and which servos keep torque while holding?
#
# b) Set cfg's safe_state to "torque_off" (load_hardware_config(..., safe_state="torque_off")) and
#    repeat fault_run: what changes for a robot standing on the floor?
#
# c) Run the physics bus with plant_rate_hz=38.0 (run_through_bus(..., plant_rate_hz=38.0)): goals now
#    reach the simulation once per control period, like the direct run but late. How do the rise, the
#    path gap and the tracking RMS change?
#
# d) In a shell, start `weaver hardware emulate --physics slope_20` and run `weaver hardware stand` against
#    it; then `kill -STOP` the stand process for half a second. What does the run report, and why does
#    the robot not fall although its servos stopped (e-manual, Bus Watchdog(98))?
