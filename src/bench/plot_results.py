#!/usr/bin/python3
"""Plots of exc-bench: plot_results.py RESULTS_DIR [EXPERIMENT ...].

Reads RESULTS_DIR/<experiment>.trace.json (written by `exc-bench ... --out DIR` or `exc-bench all`)
and writes RESULTS_DIR/<experiment>.png for the experiments that have a plot. With no experiment
named, plots every trace file found. Needs matplotlib: run it with Debian's /usr/bin/python3
(package python3-matplotlib). Exit status 0 when every requested plot was written.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display on build machines
import matplotlib.pyplot as plt  # noqa: E402


def load(results_dir, name):
    with open(os.path.join(results_dir, f"{name}.trace.json"), encoding="utf-8") as f:
        return json.load(f)["columns"]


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


PLOTS = {
    "pwm_sweep": plot_pwm_sweep,
    "estimator": plot_estimator,
    "joint_teleop_step": plot_joint_teleop_step,
    "dig": lambda c, o: plot_side_view(c, o, "semi-automatic dig (side view)"),
    "grade": lambda c, o: plot_side_view(c, o, "semi-automatic grade (side view)", design=True),
}


def plot_side_view(cols, out, title, design=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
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


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    results_dir = sys.argv[1]
    names = sys.argv[2:]
    if not names:
        names = [f[: -len(".trace.json")] for f in sorted(os.listdir(results_dir))
                 if f.endswith(".trace.json")]
    rc = 0
    for name in names:
        fn = PLOTS.get(name)
        if fn is None:
            continue  # this experiment has no plot
        try:
            fn(load(results_dir, name), os.path.join(results_dir, f"{name}.png"))
        except (OSError, KeyError, ValueError) as e:
            print(f"plot_results: {name}: {e}", file=sys.stderr)
            rc = 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
