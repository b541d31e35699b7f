# excavatord machine configuration. Units are in the key names (optional keys: docs/CONFIG.md):
# _deg degrees, _m metres, _s seconds, _rad_s rad/s. Frames and signs: docs/FRAMES.md.
schema_version: 1  # format of this file
name: "ze205e"  # short machine id
description: "Zoomlion ZE205E-10 (25 t): manufacturer-style nominal values, not yet calibrated (commissioned by exc-bench on plant ze205e)"  # free text
provenance:  # where these numbers came from
  date: "2026-12-15"  # ISO 8601 date of the file
  source: "exc-fit-joints"  # nominal | exc-calibrate-arm | exc-fit-joints | ...
  input_digest: "sha256:d066c62509f9a8c63387a9660688ef6722b17377e77557597b08d4e9d3991e8b"  # digest of the calibration input data
  residual_rms_m: 0.004636691333422433  # RMS residual of the fit, 0 = none [m]
  arm:  # where the arm section came from
    date: "2026-12-15"  # ISO 8601 date of the calibration
    source: "exc-calibrate-arm"  # nominal | exc-calibrate-arm
    input_digest: "sha256:14beb71dd75306aefbd13c7113f10346087b370cd965b70cf433509acb8455d0"  # sha256 of the calibration data
    residual_rms_m: 0.004636691333422433  # RMS residual of Eq. (7), 0 = none [m]
  joint_model:  # where the joint_model section came from
    date: "2026-12-15"  # ISO 8601 date of the fit
    source: "exc-fit-joints"  # nominal | exc-fit-joints
    input_digest: "sha256:d066c62509f9a8c63387a9660688ef6722b17377e77557597b08d4e9d3991e8b"  # sha256 of the sweep data
    pwm_error_p95: 0.005434543520008495  # held-out |p_f - p|, 95th percentile, fraction of full duty; 0 = none
    seconds_of_motion_s:  # sweep data per joint [s]
      boom: 35.91000000000001  # seconds of motion [s]
      stick: 37.39000000000003  # seconds of motion [s]
      bucket: 48.95000000000002  # seconds of motion [s]
arm:  # simplified arm model, Eq. (1)-(2)
  l1_m: 5.747391814477357  # boom link, foot pin -> boom/stick pin [m]
  l2_m: 2.9409368857619853  # stick link, boom/stick pin -> stick/bucket pin [m]
  alpha1_deg: 2.059828960812336  # boom sensor mounting angle
  alpha2_deg: -1.5242676649361653  # stick sensor mounting angle
  alpha3_deg: 3.0428508339496674  # bucket sensor mounting angle
  bucket_tip_m: 1.47383236444207  # stick/bucket pin -> bucket tip [m]
  bucket_bottom_deg: 35  # pin->tip line -> bucket floor angle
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
      max_speed_rad_s: 0.8  # max |omega| [rad/s]
    stick:
      min_deg: 4e+01  # lower soft limit
      max_deg: 144  # upper soft limit
      max_speed_rad_s: 1  # max |omega| [rad/s]
    bucket:
      min_deg: -31  # lower soft limit
      max_deg: 126  # upper soft limit
      max_speed_rad_s: 2  # max |omega| [rad/s]
  workspace:  # bucket tip box in S0
    z_min_m: -6  # depth floor [m]
    z_max_m: 7  # ceiling [m]
    x_min_m: 1.5  # near virtual wall [m]
    x_max_m: 10.5  # far virtual wall [m]
  efence:  # site e-fence on tip and stick end in S0, every mode
    enabled: false  # true | false
    depth_floor_m: -4  # depth floor [m]
    height_ceiling_m: 5  # height ceiling [m]
    near_wall_m: 2  # near virtual wall [m]
    far_wall_m: 9.5  # far virtual wall [m]
    band_m: 0.3  # slow-down band inside each fence [m]
joint_model:  # Eq. (9): omega = omega_m(theta) * v_n(|p|); duty p as a fraction
  boom:
    p_ref: 0.6  # reference duty of the omega_m fit
    theta_min_deg: -10.865062870782577  # fit valid from
    theta_max_deg: 33.27730163117056  # fit valid to
    positive:  # duty > 0, theta increasing
      omega_m_rad_s: [0.14873129544674102, 0.01963318909824479, 0.08510884483459699]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.6071000508979552, 1.8710659727658754, 1.3457235201067501]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.27146515062577903  # |duty| where motion starts
    negative:  # duty < 0
      omega_m_rad_s: [-0.3571182134225364, -0.20636037949117925, -0.2709034215516797]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.4667247413140635, 1.8993866389459757, 0.9085909942957725]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.22212241408823902  # |duty| where motion starts
  stick:
    p_ref: 0.6  # reference duty of the omega_m fit
    theta_min_deg: 68.81413301509125  # fit valid from
    theta_max_deg: 111.3036611261403  # fit valid to
    positive:  # duty > 0, theta increasing
      omega_m_rad_s: [0.5290582719505373, -0.34562371300763656, 0.09301343687524506]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.5392646990953464, 1.3339447272357754, 2.0524940632052253]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2819477203326487  # |duty| where motion starts
    negative:  # duty < 0
      omega_m_rad_s: [-0.5901294380878019, 0.5056780091657568, -0.19734419678383358, 0.0225366957687825]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.15563726616129558, -0.4927463021313504, 5.355693699052541, -2.2072439084204114]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.23758296930327433  # |duty| where motion starts
  bucket:
    p_ref: 0.6  # reference duty of the omega_m fit
    theta_min_deg: 11.179053314102759  # fit valid from
    theta_max_deg: 89.31001005470914  # fit valid to
    positive:  # duty > 0, theta increasing
      omega_m_rad_s: [0.3033691385580427, -0.08594565930285132, 0.10995307818767837, 0.010142638002290606, -0.019159928605764397, 0.007966638670891077]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.3576069796556969, 1.1572473472991147, 2.300800360618593, -0.7640257340114135]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.22  # |duty| where motion starts
    negative:  # duty < 0
      omega_m_rad_s: [-0.38695157543701086, 0.12281654517379638, -0.14490875360644123]  # omega_m(theta [rad]) [rad/s], ascending powers
      v_n: [-0.697278497682843, 2.213634640462391, 1.0252714261261349]  # v_n(|p|), ascending powers, v_n(p_ref) = 1
      deadzone: 0.2789519974451614  # |duty| where motion starts
gains:  # controller gains
  velocity:  # Eq. (11)-(12): normalised velocity error (omega_d - omega) / |omega_m(theta)| -> a correction of the normalised demand, through v_n^-1 with the feedforward
    boom:
      kp_per_normalised: 0.1  # proportional gain [1/n.v.]
      ki_per_normalised_s: 1  # integral gain [1/(n.v. s)]
      kd_s_per_normalised: 0  # derivative gain [s/n.v.]
      output_min: -0.5  # lower output clamp [n.v.; duty for PID alone]
      output_max: 0.5  # upper output clamp [n.v.; duty for PID alone]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp_per_normalised: 0.8  # proportional gain [1/n.v.]
      ki_per_normalised_s: 6  # integral gain [1/(n.v. s)]
      kd_s_per_normalised: 0  # derivative gain [s/n.v.]
      output_min: -0.8  # lower output clamp [n.v.; duty for PID alone]
      output_max: 0.8  # upper output clamp [n.v.; duty for PID alone]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp_per_normalised: 0.8  # proportional gain [1/n.v.]
      ki_per_normalised_s: 8  # integral gain [1/(n.v. s)]
      kd_s_per_normalised: 0  # derivative gain [s/n.v.]
      output_min: -0.6  # lower output clamp [n.v.; duty for PID alone]
      output_max: 0.6  # upper output clamp [n.v.; duty for PID alone]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  trajectory:  # Eq. (13): position error [rad] -> velocity [rad/s]
    boom:
      kp: 2  # proportional gain [1/s]
      ki: 0.1  # integral gain [1/s^2]
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp: 2  # proportional gain [1/s]
      ki: 0.1  # integral gain [1/s^2]
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp: 2  # proportional gain [1/s]
      ki: 0.1  # integral gain [1/s^2]
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  bucket_lock:  # Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]
    kp: 5  # proportional gain [1/s]
    ki: 0.2  # integral gain [1/s^2]
    kd: 0  # derivative gain
    output_min: -1  # lower output clamp [rad/s]
    output_max: 1  # upper output clamp [rad/s]
    anti_windup: conditional_integration  # none | conditional_integration | back_calculation
    tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
safety:  # supervisor thresholds
  sensor_stale_periods: 2.5  # stale after this many sensor periods without a frame [periods]
  max_sensor_rate_rad_s: 4  # implausible sensor rate [rad/s]
  max_jump_deg: 8.6  # implausible step between frames
  frozen_time_s: 0.5  # unchanged while moving -> frozen [s]
  teleop_timeout_s: 0.2  # teleop command too old -> stop [s]
  consecutive_overruns_fault: 2  # missed cycles in a row -> fault
plc:  # PLC link (PGN 0xFF10 command, 0xFF11 status)
  source_address: 0x21  # the PLC's J1939 source address
  daemon_address: 0x27  # our source address on command frames
  command_period_s: 0.01  # command frame period = control period (well inside the PLC's 50 ms watchdog) [s]
  status_timeout_s: 0.1  # no status this long -> fault [s]
velocity_estimate:  # the joint velocity estimate control feeds back
  kind: kalman  # slope (least squares over the samples) | kalman (model-based, Eq. (9) through the valves)
  valves:  # valve chain timing the Kalman estimate models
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
