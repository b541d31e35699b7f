# XCMG XE75D (7 t), the paper's small machine: what excavatord believes about it before
# calibration. Boom 3.7 m, stick 1.95 m (the published 1.9-2.1 m class), bucket tip radius 1.0 m,
# sensor mounting angles 0. Joint limits as the 20 t class (geometry scales, angles do not);
# the small machine's joints move somewhat faster. exc-calibrate-arm and exc-fit-joints replace
# these nominal values with measured ones.
#
# Unknown keys are refused; which keys are optional: docs/CONFIG.md. Units are in the key names:
# _deg degrees, _m metres, _s seconds, _rad_s rad/s. Frames and signs: docs/FRAMES.md.
schema_version: 1  # format of this file
name: "xe75d"  # short machine id
description: "XCMG XE75D (7 t): manufacturer-style nominal values, not yet calibrated"  # free text
provenance:  # where these numbers came from
  date: "2026-12-14"  # ISO 8601 date of the file
  source: "nominal"  # nominal | exc-calibrate-arm | exc-fit-joints | ...
  input_digest: ""  # digest of the calibration input data
  residual_rms_m: 0  # RMS residual of the fit, 0 = none [m]
arm:  # simplified arm model, Eq. (1)-(2)
  l1_m: 3.7  # boom link, foot pin -> boom/stick pin [m]
  l2_m: 1.95  # stick link, boom/stick pin -> stick/bucket pin [m]
  alpha1_deg: 0  # boom sensor mounting angle
  alpha2_deg: 0  # stick sensor mounting angle
  alpha3_deg: 0  # bucket sensor mounting angle
  bucket_tip_m: 1  # stick/bucket pin -> bucket tip [m]
  bucket_bottom_deg: 0  # pin->tip line -> bucket floor angle
sensors:  # inclinometers: phi_i = sign * reading(axis)
  boom:
    source_address: 0xE2  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: pitch  # pitch | roll: the axis in the arm plane
    sign: +1  # +1 | -1
    period_s: 0.01  # transmit period [s]
  stick:
    source_address: 0xE3  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: pitch  # pitch | roll: the axis in the arm plane
    sign: +1  # +1 | -1
    period_s: 0.01  # transmit period [s]
  bucket:
    source_address: 0xE4  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: roll  # pitch | roll: the axis in the arm plane
    sign: -1  # +1 | -1
    period_s: 0.01  # transmit period [s]
  cab:
    source_address: 0xE5  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: pitch  # pitch | roll: the axis in the arm plane
    sign: +1  # +1 | -1
    period_s: 0.01  # transmit period [s]
limits:  # soft limits, enforced in every mode
  joints:  # theta convention of exc/core/arm_model.hpp
    boom:
      min_deg: -39  # lower soft limit
      max_deg: 58  # upper soft limit
      max_speed_rad_s: 1  # max |omega| [rad/s]
    stick:
      min_deg: 32  # lower soft limit
      max_deg: 139  # upper soft limit
      max_speed_rad_s: 1.2  # max |omega| [rad/s]
    bucket:
      min_deg: -44  # lower soft limit
      max_deg: 105  # upper soft limit
      max_speed_rad_s: 2.5  # max |omega| [rad/s]
  workspace:  # bucket tip box in S0
    z_min_m: -4  # depth floor [m]
    z_max_m: 5  # ceiling [m]
    x_min_m: 1  # near virtual wall [m]
    x_max_m: 7  # far virtual wall [m]
joint_model:  # Eq. (9): omega = omega_m(theta) * v_n(|p|); duty p as a fraction
  boom:
    p_ref: 0.6  # reference duty of the omega_m fit
    theta_min_deg: -43  # fit valid from
    theta_max_deg: 62  # fit valid to
    positive:  # duty > 0, theta increasing
      omega_m_rad_s: [0.5]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5, 2.5]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2  # |duty| where motion starts
    negative:  # duty < 0
      omega_m_rad_s: [-0.8]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5, 2.5]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2  # |duty| where motion starts
  stick:
    p_ref: 0.6  # reference duty of the omega_m fit
    theta_min_deg: 30  # fit valid from
    theta_max_deg: 144  # fit valid to
    positive:  # duty > 0, theta increasing
      omega_m_rad_s: [0.9]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5, 2.5]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2  # |duty| where motion starts
    negative:  # duty < 0
      omega_m_rad_s: [-0.7]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5, 2.5]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2  # |duty| where motion starts
  bucket:
    p_ref: 0.6  # reference duty of the omega_m fit
    theta_min_deg: -33  # fit valid from
    theta_max_deg: 136  # fit valid to
    positive:  # duty > 0, theta increasing
      omega_m_rad_s: [1]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5, 2.5]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2  # |duty| where motion starts
    negative:  # duty < 0
      omega_m_rad_s: [-1.2]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5, 2.5]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2  # |duty| where motion starts
gains:  # controller gains
  velocity:  # Eq. (11)-(12): normalised velocity error (omega_d - omega) / |omega_m(theta)| -> duty [fraction]
    boom:
      kp_per_normalised: 0.4  # proportional gain [duty per unit normalised velocity]
      ki_per_normalised_s: 3  # integral gain [duty / (unit normalised velocity s)]
      kd_s_per_normalised: 0  # derivative gain [duty s / unit normalised velocity]
      output_min: -0.5  # lower output clamp [duty]
      output_max: 0.5  # upper output clamp [duty]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp_per_normalised: 0.4  # proportional gain [duty per unit normalised velocity]
      ki_per_normalised_s: 3  # integral gain [duty / (unit normalised velocity s)]
      kd_s_per_normalised: 0  # derivative gain [duty s / unit normalised velocity]
      output_min: -0.5  # lower output clamp [duty]
      output_max: 0.5  # upper output clamp [duty]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp_per_normalised: 0.4  # proportional gain [duty per unit normalised velocity]
      ki_per_normalised_s: 3  # integral gain [duty / (unit normalised velocity s)]
      kd_s_per_normalised: 0  # derivative gain [duty s / unit normalised velocity]
      output_min: -0.5  # lower output clamp [duty]
      output_max: 0.5  # upper output clamp [duty]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  trajectory:  # Eq. (13): position error [rad] -> velocity [rad/s]
    boom:
      kp: 2  # proportional gain
      ki: 0.1  # integral gain
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp: 2  # proportional gain
      ki: 0.1  # integral gain
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp: 2  # proportional gain
      ki: 0.1  # integral gain
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  bucket_lock:  # Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]
    kp: 3  # proportional gain
    ki: 0.2  # integral gain
    kd: 0  # derivative gain
    output_min: -1  # lower output clamp [rad/s]
    output_max: 1  # upper output clamp [rad/s]
    anti_windup: conditional_integration  # none | conditional_integration | back_calculation
    tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
safety:  # supervisor thresholds
  sensor_stale_periods: 2.5  # stale after this many sensor periods without a frame [periods]
  max_sensor_rate_rad_s: 4  # implausible joint rate [rad/s]; a link sensor may see the sum of its joints
  max_jump_deg: 8.6  # implausible step between frames
  frozen_time_s: 0.5  # unchanged while moving -> frozen [s]
  teleop_timeout_s: 0.2  # teleop command too old -> stop [s]
  consecutive_overruns_fault: 2  # missed cycles in a row -> fault
plc:  # PLC link (PGN 0xFF10 command, 0xFF11 status)
  source_address: 0x21  # the PLC's J1939 source address
  daemon_address: 0x27  # our source address on command frames
  command_period_s: 0.01  # command frame period [s]
  status_timeout_s: 0.1  # no status this long -> fault [s]
velocity_estimate:  # the joint velocity estimate control feeds back
  kind: kalman  # slope (least squares over the samples) | kalman (model-based, Eq. (9) through the valves)
  valves:  # valve chain timing the Kalman estimate models (nominal: calibration comes later)
    boom:
      dead_time_s: 0.03  # command frame -> spool moves [s]
      lag_s: 0.08  # spool first-order time constant [s]
      positive:  # duty > 0 (theta up)
        dead_time_s: 0.03  # command frame -> first motion [s]
        lag_s: 0.08  # spool first-order time constant [s]
        hysteresis: 0.04  # pilot play, full width [duty]
        deadzone: 0.18  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0  # edge's spread over the postures and loads measured
      negative:  # duty < 0 (theta down)
        dead_time_s: 0.03  # command frame -> first motion [s]
        lag_s: 0.08  # spool first-order time constant [s]
        hysteresis: 0.04  # pilot play, full width [duty]
        deadzone: 0.18  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0  # edge's spread over the postures and loads measured
    stick:
      dead_time_s: 0.03  # command frame -> spool moves [s]
      lag_s: 0.08  # spool first-order time constant [s]
      positive:  # duty > 0 (theta up)
        dead_time_s: 0.03  # command frame -> first motion [s]
        lag_s: 0.08  # spool first-order time constant [s]
        hysteresis: 0.04  # pilot play, full width [duty]
        deadzone: 0.18  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0  # edge's spread over the postures and loads measured
      negative:  # duty < 0 (theta down)
        dead_time_s: 0.03  # command frame -> first motion [s]
        lag_s: 0.08  # spool first-order time constant [s]
        hysteresis: 0.04  # pilot play, full width [duty]
        deadzone: 0.18  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0  # edge's spread over the postures and loads measured
    bucket:
      dead_time_s: 0.03  # command frame -> spool moves [s]
      lag_s: 0.08  # spool first-order time constant [s]
      positive:  # duty > 0 (theta up)
        dead_time_s: 0.03  # command frame -> first motion [s]
        lag_s: 0.08  # spool first-order time constant [s]
        hysteresis: 0.04  # pilot play, full width [duty]
        deadzone: 0.18  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0  # edge's spread over the postures and loads measured
      negative:  # duty < 0 (theta down)
        dead_time_s: 0.03  # command frame -> first motion [s]
        lag_s: 0.08  # spool first-order time constant [s]
        hysteresis: 0.04  # pilot play, full width [duty]
        deadzone: 0.18  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0  # edge's spread over the postures and loads measured
