#!/usr/bin/python3
"""Plots for exc-sim (python3-matplotlib).

  plot_plant.py side-view PINS.csv OUT.png   arm side view from `exc-sim --plot-side-view`
  plot_plant.py sweep SWEEP.csv OUT.png      constant-PWM sweeps (omega vs theta, paper Fig. 3a)
  plot_plant.py truth TRUTH.csv OUT.png      joint angles and speeds from `exc-sim --truth-csv`;
                                             with the soil's columns also the tip's path over the
                                             surface before and after, and the bucket fill
"""
import csv
import math
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LINKS = [("C", "F"), ("F", "G"), ("G", "tip"), ("C", "D"), ("D", "F"), ("C", "B"), ("B", "F"),
         ("F", "E"), ("E", "I"), ("I", "K"), ("K", "G"), ("K", "J"), ("J", "L"), ("L", "G"), ("L", "tip")]
CYLINDERS = [("A", "B"), ("D", "E"), ("I", "J")]


def side_view(path, out):
    poses = defaultdict(dict)
    ground = None
    soil = []
    with open(path) as f:
        for row in csv.DictReader(f):
            if row["pin"] == "ground":
                ground = (float(row["x"]), float(row["z"]))
                continue
            if row["pin"] == "soil":
                soil.append((float(row["x"]), float(row["z"])))
                continue
            poses[int(row["pose"])][row["pin"]] = (float(row["x"]), float(row["z"]))
    fig, ax = plt.subplots(figsize=(10, 6))
    colours = ["tab:blue", "tab:orange", "tab:green"]
    for k, pins in sorted(poses.items()):
        c = colours[k % len(colours)]
        for a, b in LINKS:
            ax.plot([pins[a][0], pins[b][0]], [pins[a][1], pins[b][1]], color=c, lw=2)
        for a, b in CYLINDERS:
            ax.plot([pins[a][0], pins[b][0]], [pins[a][1], pins[b][1]], color="k", lw=4, alpha=0.6)
        for name, (x, z) in pins.items():
            ax.plot(x, z, "o", color=c, ms=3)
            if k == 1:
                ax.annotate(name, (x, z), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if soil:
        # The earthmoving soil's surface profile (docs/SOIL.md), filled down to the plot's bottom.
        xs, zs = zip(*soil)
        bottom = min(min(zs) - 1.0, ax.get_ylim()[0])
        ax.fill_between(xs, zs, bottom, color="saddlebrown", alpha=0.3, lw=0)
        ax.plot(xs, zs, color="saddlebrown", lw=1.5, label="soil surface")
    elif ground:
        ax.axhline(ground[1], color="saddlebrown", lw=1)
        ax.axvspan(ground[0], ax.get_xlim()[1], ymax=0.02, color="saddlebrown", alpha=0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x in S0 [m]")
    ax.set_ylabel("z in S0 [m]")
    ax.set_title("arm side view (pins at 15 %, 50 %, 85 % of every joint range)")
    ax.grid(True, alpha=0.3)
    fig.savefig(out, dpi=120, bbox_inches="tight")


def sweep(path, out):
    data = defaultdict(lambda: ([], []))
    joint = 0
    with open(path) as f:
        for row in csv.DictReader(f):
            joint = int(row["joint"])
            th, om = data[float(row["duty"])]
            th.append(math.degrees(float(row["theta"])))
            om.append(float(row["omega"]))
    fig, ax = plt.subplots(figsize=(9, 5))
    for duty, (th, om) in sorted(data.items()):
        ax.plot(th, om, lw=1, label=f"{duty * 100:+.0f} %")
    ax.set_xlabel(f"theta_{joint + 1} [deg]")
    ax.set_ylabel(f"omega_{joint + 1} [rad/s]")
    ax.set_title("constant-PWM sweeps (cf. paper Fig. 3a)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, alpha=0.3)
    fig.savefig(out, dpi=120, bbox_inches="tight")


def truth(path, out):
    cols = defaultdict(list)
    with open(path) as f:
        for row in csv.DictReader(f):
            for k, v in row.items():
                cols[k].append(float(v))
    soil = "z0" in cols and "profile_dx" in cols and cols["profile_dx"] and cols["profile_dx"][-1] > 0
    if soil:
        fig = plt.figure(figsize=(10, 10))
        a1 = fig.add_subplot(4, 1, 1)
        a2 = fig.add_subplot(4, 1, 2, sharex=a1)
        a3 = fig.add_subplot(4, 1, 3, sharex=a1)
        a4 = fig.add_subplot(4, 1, 4)
        a3.plot(cols["t_s"], cols["fill_fraction"], label="bucket fill (of heaped capacity)")
        a3.set_ylabel("fill [-]")
        a3b = a3.twinx()
        a3b.plot(cols["t_s"], [v / 1e3 for v in cols["soil_fx"]], color="tab:red", lw=0.8, label="cut force x")
        a3b.plot(cols["t_s"], [v / 1e3 for v in cols["soil_fz"]], color="tab:purple", lw=0.8, label="cut force z")
        a3b.set_ylabel("kN")
        a3.legend(loc="upper left", fontsize=7)
        a3b.legend(loc="upper right", fontsize=7)
        # The surface before (first row) and after (last row), the tip's path over it (Fig. 13 style).
        n = sum(1 for k in cols if k.startswith("z") and k[1:].isdigit())
        for row, style, name in ((0, "--", "surface before"), (-1, "-", "surface after")):
            x0, dx = cols["profile_x0"][row], cols["profile_dx"][row]
            a4.plot([x0 + dx * k for k in range(n)], [cols[f"z{k}"][row] for k in range(n)], style,
                    color="saddlebrown", label=name)
        a4.plot(cols["tip_x"], cols["tip_z"], color="tab:blue", lw=0.8, label="tip path")
        a4.set_aspect("equal")
        a4.set_xlabel("x in S0 [m]")
        a4.set_ylabel("z in S0 [m]")
        a4.legend(fontsize=7)
        a4.grid(True, alpha=0.3)
    else:
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for j in (1, 2, 3):
        a1.plot(cols["t_s"], [math.degrees(v) for v in cols[f"theta{j}"]], label=f"theta{j}")
        a2.plot(cols["t_s"], cols[f"omega{j}"], label=f"omega{j}")
    a1.set_ylabel("deg")
    a2.set_ylabel("rad/s")
    (a3 if soil else a2).set_xlabel("t [s]")
    a1.legend()
    a2.legend()
    fig.savefig(out, dpi=120, bbox_inches="tight")


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("side-view", "sweep", "truth"):
        sys.stderr.write(__doc__)
        return 2
    {"side-view": side_view, "sweep": sweep, "truth": truth}[sys.argv[1]](sys.argv[2], sys.argv[3])
    return 0


if __name__ == "__main__":
    sys.exit(main())
