#!/usr/bin/env python3
"""PNGs of an exc-calibrate-arm or exc-fit-joints JSON report.

    plot_calibration.py arm    REPORT.json OUT_DIR   residuals per pose pair with the sigma band; loss
                                                     surfaces with the optimum and its sigma ellipse (Fig. 6)
    plot_calibration.py joints REPORT.json OUT_DIR   omega_m(theta) with its data, v_n(p) with measured
                                                     levels apart from extrapolation, the PWM error of all
                                                     joints on one scale with the goal (Figs. 3b, 3c, 7)

Exit 3 (with a note on stderr) when matplotlib is missing, 2 on a bad report.
"""
import json
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_calibration.py: python3-matplotlib is not installed; no plots drawn\n")
    sys.exit(3)


def poly(c, x):
    return sum(ci * x**i for i, ci in enumerate(c))


def sigma_ellipse(cov, center, n=100):
    """The 1-sigma ellipse of a 2 x 2 covariance around center, or None without one."""
    import numpy as np

    if cov is None or any(v is None for row in cov for v in row):
        return None
    c = np.array(cov, dtype=float)
    vals, vecs = np.linalg.eigh(c)
    if not np.all(np.isfinite(vals)) or vals.min() < 0:
        return None
    t = np.linspace(0, 2 * np.pi, n)
    pts = vecs @ (np.sqrt(vals)[:, None] * np.vstack([np.cos(t), np.sin(t)]))
    return center[0] + pts[0], center[1] + pts[1]


def arm(report, out, stem):
    """Residuals per pose pair with the sigma band; loss surfaces with the optimum and its ellipse."""
    import numpy as np

    res = report["residuals"]
    sigma_mm = 1000.0 * report.get("sigma_m", 0.0)
    fig, ax = plt.subplots(figsize=(max(8, 0.35 * len(res)), 4.2))
    xs = range(len(res))
    if sigma_mm > 0:
        ax.axhspan(-3 * sigma_mm, 3 * sigma_mm, color="tab:green", alpha=0.08, label=f"±3σ ({3 * sigma_mm:.0f} mm)")
        ax.axhspan(-sigma_mm, sigma_mm, color="tab:green", alpha=0.18, label=f"±σ = {sigma_mm:.1f} mm (measurement)")
    outside = sum(1 for r in res if sigma_mm > 0 and max(abs(r["dx_m"]), abs(r["dz_m"])) * 1000 > 3 * sigma_mm)
    print(f"plot_calibration.py: residuals of {len(res)} pose pairs, sigma band {sigma_mm:.1f} mm, "
          f"{outside} beyond 3 sigma")
    ax.bar([i - 0.2 for i in xs], [r["dx_m"] * 1000 for r in res], 0.4, label="x", color="C0")
    ax.bar([i + 0.2 for i in xs], [r["dz_m"] * 1000 for r in res], 0.4, label="z", color="C1")
    for i, r in enumerate(res):
        if r["outlier"]:
            ax.annotate("outlier", (i, 0), rotation=90, color="red")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xticks(list(xs))
    ax.set_xticklabels([f'{r["a"]}→{r["b"]}\n{"tip" if r.get("point") == "tip" else "stick"}' for r in res],
                       fontsize=6)
    ax.set_xlabel("pose pair (measured displacement from pose a to pose b)")
    ax.set_ylabel("measured − model [mm]")
    ax.set_title(f'Eq. (7) residuals per pose pair: RMS {report["rms_residual_m"] * 1000:.2f} mm, '
                 f'{report.get("poses_used", "?")} poses')
    ax.legend(fontsize=7, ncol=4, loc="upper right")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    files = [os.path.join(out, stem + ".residuals.png")]
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    surfaces = report.get("loss_surfaces", [])
    fig, axes = plt.subplots(1, max(1, len(surfaces)), figsize=(5.5 * max(1, len(surfaces)), 4.6), squeeze=False)
    for ax, s in zip(axes[0], surfaces):
        X, Y = np.meshgrid(s["x"], s["y"])
        Z = np.array(s["loss_m2"], dtype=float).reshape(len(s["y"]), len(s["x"])) * 1e6
        cs = ax.contourf(X, Y, Z, levels=20, cmap="viridis")
        ax.contour(X, Y, Z, levels=10, colors="white", linewidths=0.4, alpha=0.6)
        fig.colorbar(cs, ax=ax, label="loss [mm²]")
        ox, oy = s["optimum"]
        ax.plot([ox], [oy], "r+", ms=14, mew=2, label=f"optimum ({ox:.4g}, {oy:.4g})")
        e = sigma_ellipse(s.get("covariance"), (ox, oy))
        if e is not None:
            ax.plot(e[0], e[1], color="red", lw=1.4, label="1σ ellipse (covariance)")
            # The ellipse is often far smaller than the grid: a zoom of +-4 sigma beside it.
            sx, sy = s["covariance"][0][0] ** 0.5, s["covariance"][1][1] ** 0.5
            print(f'plot_calibration.py: {s["x_name"]} x {s["y_name"]}: 1-sigma ellipse, sigma {sx:.3g} / {sy:.3g}')
            if 8 * sx < (max(s["x"]) - min(s["x"])) / 5:
                ins = ax.inset_axes([0.62, 0.62, 0.35, 0.35])
                ins.plot(e[0], e[1], color="red", lw=1.2)
                ins.plot([ox], [oy], "r+", ms=8)
                ins.set_xlim(ox - 4 * sx, ox + 4 * sx)
                ins.set_ylim(oy - 4 * sy, oy + 4 * sy)
                ins.tick_params(labelsize=5)
                ins.set_title("zoom ±4σ", fontsize=6)
            for k, (name, o) in enumerate(((s["x_name"], ox), (s["y_name"], oy))):
                sd = s["covariance"][k][k] ** 0.5
                ax.text(0.02, 0.97 - 0.06 * k, f"σ {name} = {sd:.3g}", transform=ax.transAxes, va="top",
                        color="white", fontsize=9, fontweight="bold")
        ax.set_xlabel(s["x_name"])
        ax.set_ylabel(s["y_name"])
        ax.set_title(f'loss around the optimum: {s["x_name"]} × {s["y_name"]}', fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    files.append(os.path.join(out, stem + ".loss_surface.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files


def pwm_goal(report):
    """The PWM error goal the fit judged against (its goals_missed lines name it; 0.01 shipped)."""
    for line in report.get("goals_missed", []):
        if "above the goal " in line:
            try:
                return float(line.rsplit("above the goal ", 1)[1].split()[0])
            except ValueError:
                pass
    return report.get("pwm_error_goal", 0.01)


def joints(report, out, stem):
    """omega_m with its data, v_n with measured levels apart from extrapolation, PWM error."""
    names = [n for n, j in report["joints"].items() if j["fitted"]]
    files = []
    ncol = max(1, len(names))
    fig, axes = plt.subplots(1, ncol, figsize=(4.8 * ncol, 4.0), squeeze=False)
    for ax, n in zip(axes[0], names):
        j = report["joints"][n]
        for d, col in (("positive", "C0"), ("negative", "C1")):
            g = j[d]
            if g["stage1"]:
                th = [p[0] for p in g["stage1"]]
                ax.plot(th, [p[1] for p in g["stage1"]], ".", ms=2, color=col, alpha=0.35,
                        label=f"{d}: data ({len(th)} samples)")
                lo, hi = min(th), max(th)
                grid = [lo + (hi - lo) * k / 100 for k in range(101)]
                cv = g.get("omega_m_cv_rms_rad_s")
                ax.plot(grid, [poly(g["omega_m"], t) for t in grid], color=col, lw=2,
                        label=f'{d}: ω_m fit (deg {g["omega_m_degree"]}' +
                              (f", CV RMS {cv:.3f}" if isinstance(cv, (int, float)) else "") + ")")
        ax.set_title(f"{n}: ω_m(θ) at p_ref {j['p_ref']}")
        ax.set_xlabel("θ [rad]")
        ax.set_ylabel("ω [rad/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    files.append(os.path.join(out, stem + ".omega_m.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, ncol, figsize=(4.8 * ncol, 4.0), squeeze=False)
    for ax, n in zip(axes[0], names):
        j = report["joints"][n]
        for d, col in (("positive", "C0"), ("negative", "C1")):
            g = j[d]
            lv = [p[0] for p in g["levels"]]
            ax.plot(lv, [p[1] for p in g["levels"]], "o", color=col, label=f"{d}: measured")
            ax.plot(g["still_levels"], [0] * len(g["still_levels"]), "x", color=col, ms=7,
                    label=f"{d}: did not move")
            dz = g["deadzone"]
            lo, hi = (min(lv), max(lv)) if lv else (dz, dz)

            def curve(a, b):
                grid = [a + (b - a) * k / 60 for k in range(61)]
                return grid, [max(0.0, poly(g["v_n"], p)) for p in grid]

            ax.plot([0, dz], [0, 0], color=col, lw=1.5)
            gx, gy = curve(max(dz, lo), hi)
            ax.plot(gx, gy, color=col, lw=1.8, label=f"{d}: fit over the data, dead zone {dz:.3f}")
            for a, b in ((dz, lo), (hi, 1.0)):
                if b > a + 1e-9:
                    gx, gy = curve(a, b)
                    ax.plot(gx, gy, color=col, lw=1.2, ls="--")
        ax.plot([], [], color="0.4", ls="--", label="extrapolated (no data)")
        ax.set_title(f"{n}: v_n(|p|)")
        ax.set_xlabel("|duty|")
        ax.set_ylabel("v_n")
        ax.set_xlim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    files.append(os.path.join(out, stem + ".v_n.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    # The PWM error of every joint on one scale, with the goal: which joint misses it is visible.
    goal = pwm_goal(report)
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    for k, n in enumerate(names):
        j = report["joints"][n]
        h = j["holdout"]
        ax.plot([p[0] for p in h], [p[1] - p[0] for p in h], ".", ms=3, color=f"C{k}",
                label=f"{n}: p95 {j['pwm_error_p95']:.4f}" + (" (missed)" if j["pwm_error_p95"] > goal else ""))
    missed = [n for n in names if report["joints"][n]["pwm_error_p95"] > goal]
    print(f"plot_calibration.py: PWM error of {len(names)} joints on one scale, goal {goal:g}, missed: "
          f"{', '.join(missed) if missed else 'none'}")
    ax.axhspan(-goal, goal, color="tab:green", alpha=0.12, label=f"goal: p95 of |p_f − p| ≤ {goal:g}")
    ax.axhline(goal, color="tab:green", lw=1.0)
    ax.axhline(-goal, color="tab:green", lw=1.0)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_title(f"Eq. (10) PWM error on held-out samples, all joints; worst p95 {report['pwm_error_p95']:.4f}")
    ax.set_xlabel("applied duty p")
    ax.set_ylabel("p_f − p (held-out samples)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    files.append(os.path.join(out, stem + ".pwm_error.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("arm", "joints"):
        sys.stderr.write(__doc__)
        return 2
    try:
        with open(sys.argv[2]) as f:
            report = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write(f"plot_calibration.py: {sys.argv[2]}: {e}\n")
        return 2
    stem = os.path.splitext(os.path.basename(sys.argv[2]))[0]
    files = (arm if sys.argv[1] == "arm" else joints)(report, sys.argv[3], stem)
    for f in files:
        print(f"plot_calibration.py: wrote {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
