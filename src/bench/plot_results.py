#!/usr/bin/python3
"""Plots of exc-bench: plot_results.py RESULTS_DIR [EXPERIMENT ...].

Reads the trace files of each experiment, RESULTS_DIR/*.trace.json (written by `exc-bench ... --out
DIR` or `exc-bench all`; a trace names its experiment), and writes the experiment's PNGs into
RESULTS_DIR (PLOTS below: grade.png and grade_profile.png, dig.png and dig_profile.png, velocity.png,
trajectory.png, bucket_lock.png, ...). With no experiment named, plots every experiment found. Needs matplotlib: run it with Debian's /usr/bin/python3
(package python3-matplotlib). Exit status 0 when every requested plot was written.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display on build machines
import matplotlib.pyplot as plt  # noqa: E402


def load_traces(results_dir):
    """{experiment: {trace name: (columns, attributes)}} of every trace file in results_dir."""
    out = {}
    for f in sorted(os.listdir(results_dir)):
        if not f.endswith(".trace.json"):
            continue
        with open(os.path.join(results_dir, f), encoding="utf-8") as fh:
            j = json.load(fh)
        name = f[: -len(".trace.json")]
        out.setdefault(j.get("experiment", name), {})[name] = (j["columns"], j.get("attributes", {}))
    return out


def save(fig, out, dpi=110):
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def rms(v):
    return (sum(x * x for x in v) / len(v)) ** 0.5 if v else float("nan")


def plot_grade_profile(cols, attrs, out):
    """The grade as it is judged: finished surface minus design along the line, in centimetres."""
    x = cols["profile_x_m"]
    dev_cm = [100.0 * d for d in cols["profile_deviation_m"]]
    tol_cm = 100.0 * float(attrs.get("tolerance_m", "0.03"))
    # The experiment's own figures (every cell) when it wrote them, else from the profile drawn.
    rms_cm = 100.0 * float(attrs["rms_m"]) if "rms_m" in attrs else rms(dev_cm)
    max_cm = 100.0 * float(attrs["max_m"]) if "max_m" in attrs else max(abs(d) for d in dev_cm)
    fig, ax = plt.subplots(figsize=(8.5, 4))
    ax.axhspan(-tol_cm, tol_cm, color="tab:green", alpha=0.12, label=f"±{tol_cm:.1f} cm tolerance (goal)")
    ax.axhline(0.0, color="k", lw=0.8, label="design line")
    ax.plot(x, dev_cm, color="saddlebrown", lw=1.4, label="finished surface − design")
    out_idx = [k for k, d in enumerate(dev_cm) if abs(d) > tol_cm]
    if out_idx:
        ax.plot([x[k] for k in out_idx], [dev_cm[k] for k in out_idx], "o", ms=3, color="tab:red",
                label="outside the tolerance")
    lim = max(1.5 * tol_cm, 1.15 * max((abs(d) for d in dev_cm), default=0.0))
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("x along the line, in S0 [m]")
    ax.set_ylabel("surface − design [cm] (+ above, − below)")
    ax.set_title("Grade: finished surface against the design line")
    ax.text(0.01, 0.97, f"RMS {rms_cm:.2f} cm   max |dev| {max_cm:.2f} cm   ({len(x)} cells)",
            transform=ax.transAxes, va="top", fontsize=11, fontweight="bold",
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="0.7"))
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    save(fig, out, 120)
    print(f"plot_results: {os.path.basename(out)}: RMS {rms_cm:.2f} cm, max {max_cm:.2f} cm, band ±{tol_cm:.1f} cm, "
          f"{len(out_idx)} of {len(x)} cells outside")


def plot_dig_profile(cols, attrs, out):
    """The cut each cycle left (depth below the surface before, cm) and the bucket's fill."""
    x = cols["surface_x_m"]
    before = cols["surface_before_m"]
    stages = [k for k in sorted(cols) if k.startswith("surface_cycle")] + ["surface_after_m"]
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8.5, 6.5), gridspec_kw={"height_ratios": [3, 2]})
    cmap = plt.get_cmap("viridis")
    for k, key in enumerate(stages):
        cut = [100.0 * (b - a) for b, a in zip(before, cols[key])]
        label = f"after cycle {k + 1}" if key != "surface_after_m" else f"after cycle {k + 1} (end)"
        ax.plot(x, cut, color=cmap(k / max(1, len(stages) - 1)), lw=1.3, label=label)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("x in S0 [m]")
    ax.set_ylabel("cut [cm] (+ removed, − piled)")
    ax.set_title("Dig: the cut each cycle left (surface before minus after)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fills = cols.get("fill_per_cycle", [])
    t, fill, cyc = cols.get("t_s", []), cols.get("fill_fraction", []), cols.get("cycle", [])
    for c in sorted(set(cyc)):
        idx = [k for k, v in enumerate(cyc) if v == c]
        bx.plot([t[k] for k in idx], [100.0 * fill[k] for k in idx], lw=1.1, label=f"cycle {int(c)}")
    for c, f in enumerate(fills):
        bx.text(0.01 + 0.2 * c, 0.92, f"cycle {c + 1}: {100 * f:.0f} % full", transform=bx.transAxes,
                va="top", fontsize=10, fontweight="bold")
    bx.axhline(80.0, color="tab:green", ls="--", lw=0.8, label="goal 80 %")
    bx.set_ylim(0, 110)
    bx.set_xlabel("time from the dig's start [s]")
    bx.set_ylabel("bucket fill [%] (truth)")
    bx.legend(fontsize=7, loc="lower right")
    bx.grid(alpha=0.3)
    save(fig, out, 120)


def plot_velocity(traces, out):
    """FF-PID joint rate: demand, truth and estimate (the paper's Figs. 8 and 9)."""
    fig, axes = plt.subplots(2, 1, figsize=(8.5, 6.5))
    step = traces.get("velocity_ffpid_stick_step")
    if step:
        c = step[0]
        ax = axes[0]
        ax.plot(c["t_s"], c["omega_d_rad_s"], "k--", lw=1.0, label="demand ω_d")
        ax.plot(c["t_s"], c["omega_ffpid_rad_s"], color="tab:blue", lw=1.2, label="FF-PID, truth")
        ax.plot(c["t_s"], c["omega_ffpid_estimate_rad_s"], color="tab:orange", lw=0.9, ls=":",
                label="FF-PID, daemon estimate")
        ax.plot(c["t_s"], c["omega_ff_rad_s"], color="0.6", lw=0.9, label="FF alone, truth")
        ax.set_title("Stick rate steps (cf. paper Fig. 8)")
        ax.set_ylabel("ω stick [rad/s]")
    low = traces.get("velocity_ffpid_boom_low_speed")
    if low:
        c = low[0]
        ax = axes[1]
        ax.plot(c["t_s"], c["omega_d_rad_s"], "k--", lw=1.0, label="demand ω_d")
        ax.plot(c["t_s"], c["omega_rad_s"], color="tab:blue", lw=1.2, label="FF-PID, truth")
        ax.plot(c["t_s"], c["omega_estimate_rad_s"], color="tab:orange", lw=0.9, ls=":",
                label="daemon estimate")
        ax.set_title("Boom at low speed (cf. paper Fig. 9)")
        ax.set_ylabel("ω boom [rad/s]")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, out)


def plot_trajectory(traces, out):
    """Lines of the tip: tip error and each joint's rate, demand / truth / estimate (Figs. 10, 11)."""
    shown = [n for n in ("trajectory_line_horizontal", "trajectory_line_vertical") if n in traces]
    shown = shown or sorted(traces)[:2]
    fig, axes = plt.subplots(4, len(shown), figsize=(5.5 * len(shown), 9), sharex="col", squeeze=False)
    for col, name in enumerate(shown):
        c = traces[name][0]
        t = c["t_s"]
        ax = axes[0][col]
        ax.plot(t, [100.0 * e for e in c["error_m"]], color="tab:red", lw=1.0)
        ax.set_ylabel("tip error [cm] (truth)")
        ax.set_title(name.replace("trajectory_", "").replace("_", " "))
        for row, joint in enumerate(("boom", "stick", "bucket"), start=1):
            ax = axes[row][col]
            ax.plot(t, c[f"{joint}_omega_d_rad_s"], "k--", lw=0.9, label="demand")
            ax.plot(t, c[f"{joint}_omega_true_rad_s"], color="tab:blue", lw=1.1, label="truth")
            ax.plot(t, c[f"{joint}_omega_est_rad_s"], color="tab:orange", lw=0.8, ls=":", label="estimate")
            ax.set_ylabel(f"ω {joint} [rad/s]")
        axes[-1][col].set_xlabel("time [s]")
        axes[1][col].legend(fontsize=7)
    for row in axes:
        for ax in row:
            ax.grid(alpha=0.3)
    save(fig, out)


def plot_bucket_lock(traces, out):
    """The bucket angle held by the lock: the angle at the lock (demand), truth, estimate (Fig. 12)."""
    shown = [n for n in ("bucket_lock_slow", "bucket_lock_fast") if n in traces]
    fig, axes = plt.subplots(len(shown), 1, figsize=(8.5, 3.2 * len(shown)), squeeze=False)
    for ax, name in zip(axes[:, 0], shown):
        c, attrs = traces[name]
        t = c["t_s"]
        ax.plot(t, c["demand_deg"], "k--", lw=1.0, label="demand (angle at the lock)")
        ax.plot(t, c["truth_deg"], color="tab:blue", lw=1.2, label="truth")
        ax.plot(t, c["estimate_deg"], color="tab:orange", lw=0.9, ls=":", label="daemon estimate")
        err = [abs(a - b) for a, b in zip(c["truth_deg"], c["demand_deg"])]
        ax.text(0.01, 0.95, f"mean |error| {sum(err) / len(err):.2f}°, max {max(err):.2f}°",
                transform=ax.transAxes, va="top", fontsize=10, fontweight="bold")
        ax.set_ylabel("bucket angle Θ [deg]")
        ax.set_title(attrs.get("title", name))
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(alpha=0.3)
    axes[-1][0].set_xlabel("time [s]")
    save(fig, out)


def plot_pwm_sweep(cols, out):
    duty, theta, omega = cols["duty"], cols["theta_rad"], cols["omega_rad_s"]
    fig, ax = plt.subplots(figsize=(8.5, 4.5))
    levels = sorted(set(duty), key=lambda d: (d < 0, abs(d)))
    cmap = plt.get_cmap("viridis")
    mags = sorted({abs(d) for d in levels})
    for d in levels:
        xs = [t for t, p in zip(theta, duty) if p == d]
        ys = [w for w, p in zip(omega, duty) if p == d]
        color = cmap(mags.index(abs(d)) / max(1, len(mags) - 1))
        ax.plot(xs, ys, "-" if d > 0 else "--", color=color, lw=1.2,
                label=f"p = {d:+.2f}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("stick joint angle θ₂ [rad]")
    ax.set_ylabel("stick joint rate ω₂ [rad/s] (true)")
    ax.set_title("Stick at constant PWM: ω vs θ (cf. paper Fig. 3(a))")
    ax.legend(ncol=1, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_estimator(cols, out):
    t = cols["t_s"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, joint in zip(axes, ("boom", "stick", "bucket")):
        ax.plot(t, cols[f"{joint}_omega_true"], color="k", lw=1.0, label="true")
        ax.plot(t, cols[f"{joint}_omega_est"], color="tab:orange", lw=0.9, label="daemon estimate")
        ax.set_ylabel(f"ω {joint} [rad/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Joint-rate estimate vs truth during joint-teleop moves")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_joint_teleop_step(cols, out):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    targets = sorted(set(cols["target_rad_s"]))
    cmap = plt.get_cmap("tab10")
    for i, w_d in enumerate(targets):
        idx = [k for k, v in enumerate(cols["target_rad_s"]) if v == w_d]
        t = [cols["t_s"][k] for k in idx]
        ax.plot(t, [cols["omega_true_rad_s"][k] for k in idx], color=cmap(i), lw=1.2,
                label=f"true, target {w_d:.1f}")
        ax.plot(t, [cols["omega_est_rad_s"][k] for k in idx], color=cmap(i), lw=0.8, ls=":",
                label=f"estimate, target {w_d:.1f}")
        ax.axhline(w_d, color=cmap(i), lw=0.6, ls="--")
    ax.set_xlabel("time from the step [s]")
    ax.set_ylabel("stick joint rate [rad/s]")
    ax.set_title("Stick joint-teleop steps, open-loop feedforward (dashed: prediction)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_side_view(cols, out, title, design=None):
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(cols["surface_x_m"], cols["surface_before_m"], color="0.6", label="surface before")
    ax.plot(cols["surface_x_m"], cols["surface_after_m"], color="saddlebrown", label="surface after")
    if "ref_x_m" in cols:
        ax.plot(cols["ref_x_m"], cols["ref_z_m"], "--", color="tab:blue", lw=0.8, label="tip reference")
    ax.plot(cols["tip_x_m"], cols["tip_z_m"], color="tab:red", lw=0.8, label="tip (truth)")
    if design:
        ax.plot(cols["design_x_m"], cols["design_z_m"], "k:", label="design line")
    ax.set_xlabel("x in S0 [m]")
    ax.set_ylabel("z in S0 [m]")
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def single(fn, trace_name):
    """A plot of one trace of the experiment (the trace named like the experiment)."""
    return lambda traces, out: fn(*traces[trace_name], out) if trace_name in traces else fn(
        *next(iter(traces.values())), out)


def columns_only(fn):
    return lambda cols, attrs, out: fn(cols, out)


# experiment -> [(png, plot(traces, out))]; traces = {trace name: (columns, attributes)}.
PLOTS = {
    "pwm_sweep": [("pwm_sweep.png", single(columns_only(plot_pwm_sweep), "pwm_sweep"))],
    "estimator": [("estimator.png", single(columns_only(plot_estimator), "estimator"))],
    "joint_teleop_step": [("joint_teleop_step.png",
                           single(columns_only(plot_joint_teleop_step), "joint_teleop_step"))],
    "dig": [("dig.png", single(lambda c, a, o: plot_side_view(c, o, "semi-automatic dig (side view)"), "dig")),
            ("dig_profile.png", single(plot_dig_profile, "dig"))],
    "grade": [("grade.png", single(lambda c, a, o: plot_side_view(c, o, "semi-automatic grade (side view)",
                                                                  design=True), "grade")),
              ("grade_profile.png", single(plot_grade_profile, "grade"))],
    "velocity": [("velocity.png", plot_velocity)],
    "trajectory": [("trajectory.png", plot_trajectory)],
    "bucket_lock": [("bucket_lock.png", plot_bucket_lock)],
}


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    results_dir = sys.argv[1]
    names = sys.argv[2:]
    traces = load_traces(results_dir)
    rc = 0
    for name in names or sorted(traces):
        for png, fn in PLOTS.get(name, []):  # an experiment without a plot draws nothing
            try:
                fn(traces[name], os.path.join(results_dir, png))
            except (OSError, KeyError, ValueError, StopIteration) as e:
                print(f"plot_results: {name}: {png}: {e!r}", file=sys.stderr)
                rc = 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
