#!/usr/bin/python3
"""Plots of a session log: plot_log.py OUT (the CSV directory exc-log wrote).

Writes OUT/session.png (joint angles, estimate against the simulator's truth when the log has it;
the duties sent; the mode, faults and task states over time), OUT/tip_path.png (the bucket tip in
the side view), and, when the log holds a grade or a dig task and the simulator's soil,
OUT/grade_profile.png (the finished surface minus the design line in centimetres, with the
tolerance band and RMS/max, as exc-bench draws it) and OUT/dig_profile.png (the cut). Needs
matplotlib (Debian python3-matplotlib). Exit 0 written, 2 a missing state.csv, 3 no matplotlib.
"""
import csv
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")  # no display on build machines
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_log.py: python3-matplotlib is not installed; no plots drawn\n")
    sys.exit(3)

JOINTS = ("boom", "stick", "bucket")
MODES = ["neutral", "joint", "cartesian", "trajectory", "dig", "grade", "calibration"]  # arm_state_t MODE_*
KIND_DIG, KIND_GRADE = 4, 5
GRADE_TOLERANCE_M = 0.03  # the grade goal's max deviation (docs/TASKS.md)


def read(out, name):
    path = os.path.join(out, name)
    if not os.path.exists(path):
        return []
    with open(path, encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def col(rows, key):
    return [float(r[key]) for r in rows]


def rel(rows):
    """Seconds from the first row: the daemon's EXC_STATE and the simulator's truth count from
    different origins (the loop's clock, the plant's), both start with the session."""
    t = col(rows, "time_s")
    return [v - t[0] for v in t] if t else t


def plot_session(out, state, truth, status):
    t = rel(state)
    t0 = float(state[0]["time_s"])
    fig, axes = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
    for ax, j in zip(axes[:3], JOINTS):
        ax.plot(t, col(state, f"theta_{j}_rad"), color="tab:orange", lw=1.0, label="daemon estimate")
        if truth:
            ax.plot(rel(truth), col(truth, f"theta_{j}_rad"), color="k", lw=0.8, ls="--",
                    label="truth (simulator)")
        ax.set_ylabel(f"θ {j} [rad]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    for j in JOINTS:
        axes[3].plot(t, col(state, f"duty_{j}"), lw=0.9, label=j)
    axes[3].set_ylabel("duty sent")
    axes[3].legend(fontsize=7, loc="upper right")
    axes[3].grid(alpha=0.3)
    ax = axes[4]
    ax.plot(t, [float(r["mode"]) if r["mode"] != "7" else -1.0 for r in state], drawstyle="steps-post",
            color="tab:blue", label="mode")
    faults = [k for k, r in enumerate(state) if float(r["fault_code"]) != 0 or r["mode"] == "7"]
    if faults:
        ax.plot([t[k] for k in faults], [-1] * len(faults), "|", color="tab:red", ms=8, label="fault")
    for r in status:
        if r["state"] in ("3", "5", "6"):  # succeeded, failed, rejected
            ax.axvline(float(r["time_s"]) - t0, color="0.5", lw=0.6, ls=":")
            ax.text(float(r["time_s"]) - t0, len(MODES) - 0.7, r["message"][:30], rotation=90, fontsize=6, va="top")
    ax.set_yticks(range(-1, len(MODES)))
    ax.set_yticklabels(["fault"] + MODES, fontsize=7)
    ax.set_xlabel("time from the session's start [s]")
    ax.grid(alpha=0.3)
    axes[0].set_title("Session: joint angles, duties, modes and task outcomes")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "session.png"), dpi=100)
    plt.close(fig)


def plot_tip(out, state, truth, soil):
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if soil:
        ax.plot(col(soil, "x_m"), col(soil, "z_first_m"), color="0.6", label="surface, first")
        ax.plot(col(soil, "x_m"), col(soil, "z_last_m"), color="saddlebrown", label="surface, last")
    ok = [r for r in state if not math.isnan(float(r["tip_x_m"]))]
    ax.plot(col(ok, "tip_x_m"), col(ok, "tip_z_m"), color="tab:orange", lw=0.8, label="tip, daemon estimate")
    if truth:
        ax.plot(col(truth, "tip_x_m"), col(truth, "tip_z_m"), color="k", lw=0.6, ls="--", label="tip, truth")
    ax.set_aspect("equal")
    ax.set_xlabel("x in S0 [m]")
    ax.set_ylabel("z in S0 [m]")
    ax.set_title("Bucket tip in the side view")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tip_path.png"), dpi=110)
    plt.close(fig)


def plot_grade(out, grade, soil, column):
    """The last grade's design line (task_cmd_t params: start x, z, slope, length) against the
    soil when that grade ended (column), over the middle 90 % of the line (as exc-bench judges it)."""
    p = [float(v) for v in grade["params"].split()]
    x0, z0, slope, length = p[0], p[1], p[2], p[3]
    x1 = x0 - length * math.cos(slope)  # towards the cab (planning::grade_end)
    z1 = z0 + length * math.sin(slope)
    a, b = x0 + 0.05 * (x1 - x0), x1 - 0.05 * (x1 - x0)
    lo, hi = min(a, b), max(a, b)
    xs, dev = [], []
    for r in soil:
        x = float(r["x_m"])
        if lo <= x <= hi:
            xs.append(x)
            dev.append(100.0 * (float(r[column]) - (z0 + (z1 - z0) * (x - x0) / (x1 - x0))))
    if not xs:
        return
    tol = 100.0 * GRADE_TOLERANCE_M
    rms = math.sqrt(sum(d * d for d in dev) / len(dev))
    mx = max(abs(d) for d in dev)
    fig, ax = plt.subplots(figsize=(8.5, 4))
    ax.axhspan(-tol, tol, color="tab:green", alpha=0.12, label=f"±{tol:.1f} cm tolerance (goal)")
    ax.axhline(0.0, color="k", lw=0.8, label="design line")
    ax.plot(xs, dev, "o-", color="saddlebrown", ms=3, lw=1.4, label="finished surface − design")
    lim = max(1.5 * tol, 1.15 * mx)
    ax.set_ylim(-lim, lim)
    ax.text(0.01, 0.97, f"RMS {rms:.2f} cm   max |dev| {mx:.2f} cm   ({len(xs)} soil samples of the log)",
            transform=ax.transAxes, va="top", fontsize=11, fontweight="bold",
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="0.7"))
    ax.set_xlabel("x along the line, in S0 [m]")
    ax.set_ylabel("surface − design [cm]")
    ax.set_title("Grade from the session log: finished surface against the design line")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "grade_profile.png"), dpi=120)
    plt.close(fig)


def plot_dig(out, soil, column):
    fig, ax = plt.subplots(figsize=(8.5, 4))
    x = col(soil, "x_m")
    ax.plot(x, [100.0 * (f - l) for f, l in zip(col(soil, "z_first_m"), col(soil, column))],
            color="saddlebrown", lw=1.3, label="cut (the surface before minus after the first dig)")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("x in S0 [m]")
    ax.set_ylabel("cut [cm] (+ removed, − piled)")
    ax.set_title("Dig from the session log: the cut")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "dig_profile.png"), dpi=120)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    out = sys.argv[1]
    state = read(out, "state.csv")
    if not state:
        sys.stderr.write(f"plot_log.py: {out}/state.csv: missing or empty\n")
        return 2
    truth, status, soil, tasks = (read(out, n) for n in ("sim_truth.csv", "task_status.csv", "soil_profile.csv",
                                                         "task.csv"))
    plot_session(out, state, truth, status)
    plot_tip(out, state, truth, soil)
    grades = [r for r in tasks if r["kind"] == str(KIND_GRADE)]
    ends = [k for k in (soil[0].keys() if soil else []) if k.startswith("z_after_")]
    grade_ends = [k for k in ends if k.startswith("z_after_grade_")]
    dig_ends = [k for k in ends if k.startswith("z_after_dig_")]
    if soil and grades:
        plot_grade(out, grades[-1], soil, grade_ends[-1] if grade_ends else "z_last_m")
    if soil and any(r["kind"] == str(KIND_DIG) for r in tasks):
        plot_dig(out, soil, dig_ends[0] if dig_ends else "z_last_m")
    for f in ("session.png", "tip_path.png", "grade_profile.png", "dig_profile.png"):
        if os.path.exists(os.path.join(out, f)):
            print(f"plot_log.py: wrote {os.path.join(out, f)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
