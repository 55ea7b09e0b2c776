# %% [markdown]
# # Tutorial 03 -- choosing the virtual impedance (eq. 20) before any robot moves
#
# What you learn:
#   1. the impedance as a transfer function G(s) = dz/F_z = -1 / (m s^2 + b s + c) and what its
#      sign means for a standing leg (z2 points DOWN: the ground pushes with F_z < 0, the leg yields);
#   2. "pre-stressing": the robot's weight share per stance leg would sag the virtual spring by
#      m g / (3 c) -- that is why the paper compensates gravity and lets the impedance see only deviations;
#   3. how omega0 and D shape the Bode plot and the step response (overshoot, settling, bandwidth),
#      checked against the closed-form second-order formulas;
#   4. why the paper's omega0 = 0.89 1/s is either a very slow filter (literal reading, m = 1318 kg)
#      or, with a stretched virtual time base as in OpenSHC, a 3.5 Hz impedance -- and why the sandbox
#      runs it 3x stretched: the leg on its servo spring, with the force read one bus tick late and
#      quantised, keeps a gain margin of 2 only up to that stretch (core/analysis/sensing.py);
#   5. what one RK4 step per 38 Hz servo tick does to it, and at which rate it breaks.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/03_virtual_impedance.py --out results/tutorial_03   (four PNGs)
# ```

# %%
import argparse
import math
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import control as ct  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from weaver_sandbox.core import paper  # noqa: E402
from weaver_sandbox.core.analysis import continuous as co  # noqa: E402
from weaver_sandbox.core.analysis import discretisation as di  # noqa: E402
from weaver_sandbox.core.analysis import second_order as so  # noqa: E402
from weaver_sandbox.core.analysis.contact_loop import sensing_analysis  # noqa: E402
from weaver_sandbox.core.analysis.sensing import SensingChain  # noqa: E402
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, OPENSHC_TIME_SCALE, ImpedanceModel  # noqa: E402
from weaver_sandbox.core.robot import GRAVITY_M_S2, WEAVER  # noqa: E402

OUT_DIR = "results/tutorial_03"
C = paper.IMPEDANCE_STIFFNESS_N_PER_M  # 1044 N/m
RATE_HZ = WEAVER.servo_bus_rate_hz  # 38 Hz: one RK4 step per servo-bus tick
STRIDE_HZ = 1.0  # tripod stride frequency: each leg is 0.5 s in stance, 0.5 s in swing
LOAD_N = co.stance_load_n()  # M g / 3: three legs carry the body in a tripod


# %%
def step_mm(imp, t, load_n=LOAD_N):
    """Foot displacement dz (mm) after the load step F_z = -load_n (N) at t = 0."""
    return 1e3 * np.squeeze(ct.step_response(co.transfer_function(imp) * (-load_n), timepts=t).outputs)


# %%
def fig_prestress(out):
    """2. Pre-stressing: the weight share as a load step, with and without gravity compensation."""
    imp = ImpedanceModel.paper(OPENSHC_TIME_SCALE)  # a fast reading, so the sag shows within 1 s
    t = np.linspace(0.0, 1.0, 500)
    sag_mm = 1e3 * LOAD_N / C
    height_mm = 1e3 * WEAVER.nominal_body_height_m
    print(f"robot weight {WEAVER.weight_n:.1f} N -> per tripod stance leg {LOAD_N:.1f} N")
    print(f"without gravity compensation the spring sags by (m g / 3) / c = {sag_mm:.1f} mm "
          f"(all six legs on the ground: {sag_mm / 2:.1f} mm), {100 * sag_mm / height_mm:.0f} % of the "
          f"{height_mm:.0f} mm body height")
    extra = 0.2 * LOAD_N  # a 20 % load change, e.g. a neighbour leg slipping
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(t, step_mm(imp, t), label=f"no compensation: the whole {LOAD_N:.0f} N compress the spring")
    ax.plot(t, step_mm(imp, t, extra), label=f"compensated: only a {extra:.1f} N deviation is seen")
    ax.axhline(sag_mm, color="grey", ls="--", lw=1)
    ax.text(0.62, sag_mm + 0.6, f"static sag (m g/3)/c = {sag_mm:.1f} mm", fontsize=8)
    ax.set(xlabel="time after touchdown (s)", ylabel="foot displacement dz (mm)",
           title=f"Pre-stressing: c = {C:g} N/m, omega0 = {imp.omega0_effective_rad_s:.4g} rad/s (stretched x25), "
                 "D = 0.7")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    show(fig, out / "03_prestress.png")


# %%
def bode_and_step(out, name, title, impedances):
    """3. Bode magnitude (re 1/c) and load-step response for a family of impedances."""
    fig, (ax_b, ax_s) = plt.subplots(1, 2, figsize=(13, 4.8))
    f_hz = np.geomspace(0.01, RATE_HZ / 2, 500)
    for label, imp in impedances:
        mag = np.squeeze(ct.frequency_response(co.transfer_function(imp), 2 * np.pi * f_hz).magnitude)
        line, = ax_b.semilogx(f_hz, 20 * np.log10(mag * C), label=label)
        ax_b.axvline(co.bandwidth_rad_s(imp) / (2 * np.pi), color=line.get_color(), ls=":", lw=1)
        t = np.linspace(0.0, 3.0, 600)
        ax_s.plot(t, step_mm(imp, t), color=line.get_color(), label=label)
        fig_ = co.step_figures(imp, LOAD_N)  # python-control's step_info ...
        w0, d = imp.omega0_effective_rad_s, imp.damping_ratio  # ... against the textbook formulas
        thumb = f"{so.second_order_settling_approx(w0, d):.3f} s" if d < 1 else "n/a for D >= 1"
        print(f"  {label:34s} overshoot {fig_.overshoot_pct:6.2f} % (formula {100 * so.second_order_overshoot(d):6.2f})"
              f"  settling {fig_.settling_time_s:7.3f} s (exact {so.second_order_settling_time(w0, d):.3f} s,"
              f" 4/(D w0) {thumb})  bandwidth {co.bandwidth_rad_s(imp):6.3f} rad/s")
    for k in (1, 3, 5):  # a rectangular stance load has odd harmonics of the stride frequency
        ax_b.axvline(k * STRIDE_HZ, color="0.45", ls="-.", lw=1.2)
    ax_b.text(STRIDE_HZ * 1.05, -55, "stride 1, 3, 5 Hz", color="0.3", fontsize=8)
    ax_b.axhline(-3, color="grey", lw=0.8)
    ax_b.set(xlabel="frequency (Hz)", ylabel="|G| c (dB): 0 dB = static compliance 1/c", ylim=(-60, 15),
             title="Bode magnitude (dotted: -3 dB bandwidth)")
    ax_s.axhline(1e3 * LOAD_N / C, color="grey", ls="--", lw=1)
    ax_s.axvline(0.5, color="0.45", ls="-.", lw=1.2)
    ax_s.text(0.52, 2, "end of one stance phase", color="0.3", fontsize=8)
    ax_s.set(xlabel="time (s)", ylabel="dz (mm) after the load step m g / 3", title="step response")
    for ax in (ax_b, ax_s):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    show(fig, out / name)


# %%
def fig_discretisation(out):
    """5. One RK4 step per tick vs the exact zero-order hold, at 38 Hz and at two slower rates."""
    imp = ImpedanceModel.paper(OPENSHC_TIME_SCALE)
    stab, dist = di.rk4_stability_limit_hz(imp), di.rk4_distortion_limit_hz(imp)
    lit = ImpedanceModel.paper()
    print(f"literal impedance:   RK4 stable above {di.rk4_stability_limit_hz(lit):.2f} Hz, within 5 % above "
          f"{di.rk4_distortion_limit_hz(lit):.2f} Hz -- 38 Hz is far on the safe side")
    print(f"stretched impedance: RK4 stable above {stab:.2f} Hz, within 5 % of omega0 and D above {dist:.2f} Hz")
    rates = (RATE_HZ, 0.5 * (stab + dist), 0.9 * stab)
    t = np.linspace(0.0, 0.8, 800)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3), sharey=True)
    for ax, rate in zip(axes, rates, strict=True):
        ax.plot(t, step_mm(imp, t), "k-", label="continuous")
        k = np.arange(int(0.8 * rate) + 1) / rate
        for method, style in (("rk4", "rx-"), ("zoh", "bo:")):
            sys_d = di.rk4_discretise(imp, rate) if method == "rk4" else di.zoh_discretise(imp, rate)
            y = 1e3 * np.squeeze(ct.step_response(sys_d * (-LOAD_N), timepts=k).outputs)
            ax.step(k, np.clip(y, -20, 60), style, where="post", ms=5, mfc="none", lw=0.8, label=method.upper())
        rep = di.discrete_model(imp, rate, "rk4", LOAD_N)
        state = "UNSTABLE" if not rep.stable else (
            f"omega0 {100 * rep.omega0_error:.1f} %, D {100 * rep.damping_error:.1f} % off")
        ax.set_title(f"{rate:.1f} Hz, |lambda dt| = {imp.omega0_effective_rad_s / rate:.2f}\nRK4: {state}", fontsize=10)
        ax.set(xlabel="time (s)", ylim=(-20, 60))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("dz (mm) after the load step m g / 3")
    fig.suptitle(f"One RK4 step per tick, stretched reading (omega0 = {imp.omega0_effective_rad_s:.4g} rad/s): "
                 f"distorted by > 5 % below {dist:.1f} Hz, unstable below {stab:.1f} Hz", fontsize=11)
    fig.tight_layout()
    show(fig, out / "03_discretisation.png")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--out", "/tmp/figures"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 03 -- choosing the virtual impedance (eq. 20)")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
out = Path(tutorial_args(parser, ARGV).out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. The paper's numbers: eq. (20) fixes m = c / omega0^2

# %%
paper_imp = ImpedanceModel.paper()
print(f"paper: c = {C:g} N/m, omega0 = {paper_imp.omega0_virtual_rad_s} 1/s, D = {paper_imp.damping_ratio} "
      f"-> virtual mass m = {paper_imp.m_virtual_kg:.0f} kg, b = {paper_imp.b_virtual_n_s_per_m:.0f} N s/m")
print(f"poles {np.round(co.continuous_poles(paper_imp), 3)} rad/s; g = {GRAVITY_M_S2} m/s^2")

# %% [markdown]
# ## 2. Pre-stressing: the weight share would sag the virtual spring

# %%
fig_prestress(out)

# %% [markdown]
# ## 3. Choosing omega0 at D = 0.7, then D at the stretched omega0 (22.25 rad/s, 3.5 Hz)

# %%
print("omega0 family (D = 0.7):")
bode_and_step(out, "03_omega0.png", "omega0 at D = 0.7: the literal 0.89 rad/s cannot follow a 1 Hz stride", [
    (f"omega0 = {w:g} rad/s" + (" (paper, literal)" if w == 0.89 else " (paper x25)" if w == 22.25 else ""),
     ImpedanceModel.from_natural(C, w, 0.7)) for w in (0.89, 4.45, 22.25, 60.0)])

# %%
print("damping family (omega0 = 22.25 rad/s):")
bode_and_step(out, "03_damping.png", "D at omega0 = 22.25 rad/s: low D rings, high D is slow", [
    (f"D = {d:g}", ImpedanceModel.from_natural(C, 22.25, d)) for d in (0.2, 0.7, 1.0, 2.0)])

# %% [markdown]
# ## 4. Three time bases, in two numbers each
# The deflection after one stance, and the contact loop's gain margin with the force-sensing chain (servo
# spring, bus delay, current quantum, friction).

# %%
for x in (1.0, DEFAULT_TIME_SCALE, OPENSHC_TIME_SCALE):
    imp = ImpedanceModel.paper(x)
    frac = co.deflection_at(imp, LOAD_N, 0.5) * C / LOAD_N
    margin = sensing_analysis(imp, RATE_HZ, SensingChain(), LOAD_N).gain_margin
    print(f"time scale {x:>4g}: omega0 = {imp.omega0_effective_rad_s:6.2f} rad/s, settles in "
          f"{co.step_figures(imp, LOAD_N).settling_time_s:5.2f} s, reaches {100 * frac:3.0f} % of the sag "
          f"in one 0.5 s stance; 1 Hz stride / bandwidth = {2 * math.pi / co.bandwidth_rad_s(imp):.2f}; "
          f"contact-loop gain margin {margin:.2f}")

# %% [markdown]
# ## 5. One RK4 step per 38 Hz servo tick, and the rate where it breaks

# %%
fig_discretisation(out)
print(f"wrote {sorted(p.name for p in out.glob('03_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# Keep c = 1044 N/m. Find omega0 (real time) and D such that, in a 1 Hz tripod gait,
#
#   (a) a touchdown load step reaches at least 90 % of its static deflection within the 0.5 s stance,
#
#   (b) the overshoot stays below 5 %, and
#
#   (c) the leg stays stable on a 5000 N/m contact with 2 ticks of force-estimation delay at 38 Hz.
# Start from `weaver analyze impedance --grid --out results/ex03` (look at grid.png and delay.png), then
# check your choice with `weaver analyze impedance --omega0 ... --damping ... --ground-stiffness 5000`.
# Which of (a) and (c) pulls omega0 up and which pulls it down? What does that say about
# stiff floors versus soft ground?
