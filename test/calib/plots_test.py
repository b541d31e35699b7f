#!/usr/bin/python3
"""The plots people read, drawn from inputs of known content (plots_test.py SOURCE_DIR):

  - exc-bench's plot_results.py on traces of grade, dig, velocity, trajectory and bucket lock:
    every promised PNG is written; the grade profile is judged in centimetres (a profile of known
    RMS and max must be reported as such, with the goal's band and the cells outside it);
  - calib/plot_calibration.py on an exc-calibrate-arm and an exc-fit-joints report: the
    residuals, loss surface (with the covariance's ellipse), omega_m, v_n and PWM error PNGs.
Exit 0 all good, 1 a plot missing or wrong, 77 matplotlib not installed (CTest's skip).
"""
import json
import math
import os
import subprocess
import sys
import tempfile

PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable


def run(argv):
    p = subprocess.run([PYTHON] + argv, capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def write_trace(d, name, experiment, columns, attributes=None):
    with open(os.path.join(d, f"{name}.trace.json"), "w", encoding="utf-8") as f:
        json.dump({"experiment": experiment, "attributes": attributes or {}, "columns": columns}, f)


def bench_traces(d):
    xs = [4.0 + 0.1 * k for k in range(31)]
    dev = [0.02 * math.sin(k / 3.0) for k in range(31)]  # within +-2 cm
    dev[10] = 0.045  # one cell 4.5 cm above: outside the +-3 cm band
    rms = math.sqrt(sum(v * v for v in dev) / len(dev))
    surf_x = [3.0 + 0.1 * k for k in range(60)]
    write_trace(d, "grade", "grade", {
        "surface_x_m": surf_x, "surface_before_m": [-2.0] * 60, "surface_after_m": [-2.05] * 60,
        "t_s": [0.0, 1.0], "tip_x_m": [7.0, 4.0], "tip_z_m": [-2.0, -2.0], "ref_x_m": [7.0, 4.0],
        "ref_z_m": [-2.0, -2.0], "design_x_m": [7.0, 4.0], "design_z_m": [-2.05, -2.05],
        "profile_x_m": xs, "profile_deviation_m": dev},
        {"rms_m": f"{rms:.5f}", "max_m": "0.04500", "tolerance_m": "0.0300"})
    write_trace(d, "dig", "dig", {
        "surface_x_m": surf_x, "surface_before_m": [-2.0] * 60,
        "surface_cycle1_m": [-2.0 - 0.2 * (5 < k < 20) for k in range(60)],
        "surface_after_m": [-2.0 - 0.4 * (5 < k < 20) for k in range(60)],
        "t_s": [0.0, 5.0, 10.0, 15.0], "tip_x_m": [6.0] * 4, "tip_z_m": [-2.0] * 4, "ref_x_m": [6.0] * 4,
        "ref_z_m": [-2.0] * 4, "cycle": [1, 1, 2, 2], "fill_fraction": [0.0, 0.9, 0.0, 0.85],
        "fill_per_cycle": [0.9, 0.85]})
    t = [0.01 * k for k in range(200)]
    wave = [0.1 * math.sin(v) for v in t]
    write_trace(d, "velocity_ffpid_stick_step", "velocity", {
        "t_s": t, "omega_ffpid_rad_s": wave, "omega_ff_rad_s": wave, "omega_d_rad_s": wave,
        "omega_ffpid_estimate_rad_s": wave, "duty_ffpid": wave})
    write_trace(d, "velocity_ffpid_boom_low_speed", "velocity", {
        "t_s": t, "omega_rad_s": wave, "omega_d_rad_s": wave, "omega_estimate_rad_s": wave, "duty": wave})
    cols = {"t_s": t, "error_m": [0.01] * 200}
    for j in ("boom", "stick", "bucket"):
        for k in ("omega_d_rad_s", "omega_true_rad_s", "omega_est_rad_s"):
            cols[f"{j}_{k}"] = wave
    write_trace(d, "trajectory_line_horizontal", "trajectory", cols)
    write_trace(d, "trajectory_line_vertical", "trajectory", cols)
    for n in ("slow", "fast"):
        write_trace(d, f"bucket_lock_{n}", "bucket_lock", {
            "t_s": t, "demand_deg": [60.0] * 200, "truth_deg": [60.0 + w for w in wave],
            "estimate_deg": [60.0 + 0.9 * w for w in wave]}, {"title": f"bucket lock {n}"})
    return rms


def calib_reports(d):
    res = [{"line": i, "a": f"p{i}", "b": f"p{i + 1}", "point": "tip" if i > 7 else "stick_end",
            "dx_m": 0.001 * ((-1) ** i), "dz_m": 0.0005 * i / 12, "outlier": i == 3} for i in range(12)]
    g = [-0.05 + 0.005 * k for k in range(21)]
    surf = lambda: {"x": g, "y": g, "loss_m2": [x * x + y * y + x * y for y in g for x in g], "optimum": [0, 0],
                    "covariance": [[1e-6, -4e-7], [-4e-7, 2e-6]]}
    arm = {"residuals": res, "rms_residual_m": 0.001, "sigma_m": 0.002, "poses_used": 12,
           "loss_surfaces": [dict(surf(), x_name="l1_m", y_name="l2_m"),
                             dict(surf(), x_name="alpha1_deg", y_name="alpha2_deg")]}
    direction = lambda s: {"stage1": [[0.1 * k, s * (0.3 + 0.01 * k)] for k in range(20)], "omega_m": [s * 0.3, s * 0.1],
                           "omega_m_degree": 1, "omega_m_cv_rms_rad_s": 0.01, "deadzone": 0.15,
                           "levels": [[p, (p - 0.15) / 0.85] for p in (0.3, 0.5, 0.8)], "still_levels": [0.1],
                           "v_n": [-0.1765, 1.1765]}
    joints = {"pwm_error_p95": 0.012, "goals_missed": ["boom pwm_error_p95 0.012 above the goal 0.01"],
              "joints": {n: {"fitted": True, "p_ref": 0.6, "positive": direction(1), "negative": direction(-1),
                             "holdout": [[0.1 * k, 0.1 * k + 0.002] for k in range(-9, 10)],
                             "pwm_error_p95": 0.012 if n == "boom" else 0.004} for n in ("boom", "stick", "bucket")}}
    for name, rep in (("arm", arm), ("joints", joints)):
        with open(os.path.join(d, f"{name}.json"), "w", encoding="utf-8") as f:
            json.dump(rep, f)


def main():
    src = sys.argv[1]
    try:
        subprocess.run([PYTHON, "-c", "import matplotlib"], check=True, capture_output=True)
    except subprocess.CalledProcessError:
        print("SKIP: python3-matplotlib is not installed")
        return 77
    bench = next(p for p in (os.path.join(src, "src", "bench", "plot_results.py"),
                             os.path.join(src, "test", "bench", "plot_results.py")) if os.path.exists(p))
    bad = []
    with tempfile.TemporaryDirectory() as d:
        rms = bench_traces(d)
        rc, out = run([bench, d, "grade", "dig", "velocity", "trajectory", "bucket_lock"])
        print(out.strip())
        if rc != 0:
            bad.append(f"plot_results.py exited {rc}")
        for png in ("grade.png", "grade_profile.png", "dig.png", "dig_profile.png", "velocity.png", "trajectory.png",
                    "bucket_lock.png"):
            if not os.path.exists(os.path.join(d, png)):
                bad.append(f"no {png}")
        want = f"grade_profile.png: RMS {100 * rms:.2f} cm, max 4.50 cm, band ±3.0 cm, 1 of 31 cells outside"
        if want not in out:
            bad.append(f"the grade profile does not say '{want}'")
        calib_reports(d)
        script = os.path.join(src, "calib", "plot_calibration.py")
        for kind, pngs in (("arm", ("residuals", "loss_surface")), ("joints", ("omega_m", "v_n", "pwm_error"))):
            rc, out = run([script, kind, os.path.join(d, f"{kind}.json"), d])
            print(out.strip())
            if rc != 0:
                bad.append(f"plot_calibration.py {kind} exited {rc}")
            for line in {"arm": ("residuals of 12 pose pairs, sigma band 2.0 mm, 0 beyond 3 sigma",
                                 "l1_m x l2_m: 1-sigma ellipse, sigma 0.001 / 0.00141"),
                         "joints": ("PWM error of 3 joints on one scale, goal 0.01, missed: boom",)}[kind]:
                if line not in out:
                    bad.append(f"plot_calibration.py {kind} does not say '{line}'")
            for p in pngs:
                if not os.path.exists(os.path.join(d, f"{kind}.{p}.png")):
                    bad.append(f"no {kind}.{p}.png")
    for b in bad:
        print("FAIL: " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
