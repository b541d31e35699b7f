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
  gains:  # where the gains, the estimator's noise and the stop model came from
    source: "derived"  # nominal | derived
    rule: "simc/4"  # derivation rule and version, "" when nominal
    overrides: "gains.task.boom.kp_per_s, gains.task.boom.ki_per_s2, gains.task.stick.kp_per_s, gains.task.stick.ki_per_s2, gains.task.bucket.kp_per_s, gains.task.bucket.ki_per_s2"  # key paths set by hand, kept by the derivation, comma-separated
    note: "kept from the file: output clamps (the technician's speed limits), gains.velocity_lead enabled/release, gains.velocity_edge but the boom's gain_per_s and hysteresis (stick and bucket: their passes do not turn), gains.velocity_dither min_on_s and where its margin is 0 (off), limits.efence.deceleration_m_s2 (the tip's, a sum over the joints' levers), gains.task (the dig/grade loop: the rule's PI, designed on the valve chain alone, under-rejects the soil's load and left a grade uncut; designed and reported, not applied), limits.joints.*.deceleration_rad_s2 of a joint without an identified mode (it stops with its flow; the stop model's reaction time carries its valve chain)"  # what the rule left as it was (not in the model)
  valves:  # where velocity_estimate.valves came from
    date: "2026-12-25"  # ISO 8601 date of the fit
    source: "exc-fit-joints fit-timing"  # nominal | exc-fit-joints fit-timing | hand
    input_digest: "sha256:6ce9830a85da6757f7ec30cf685f7130ea04f6a80c66b66b1b485c28df5ff21d"  # sha256 of the timing data
    fit_rms_rad_s: 0.008758298534510591  # RMS of the fitted responses' joint speed, 0 = none [rad/s]
    seconds_of_motion_s:  # timing excitations per joint [s]
      boom: 41.8  # seconds of motion [s]
      stick: 41.8  # seconds of motion [s]
      bucket: 41.8  # seconds of motion [s]
    note: "identified by exc-bench commission on the simulated xe75d (seed 42; the daemon's own fit-timing through the in-process rig); the rest of this file is nominal, and commissioning identifies the machine's own"  # what the tool flagged
arm:  # simplified arm model, Eq. (1)-(2)
  l1_m: 3.7  # boom link, foot pin -> boom/stick pin [m]
  l2_m: 1.95  # stick link, boom/stick pin -> stick/bucket pin [m]
  alpha1_deg: 0  # boom sensor mounting angle
  alpha2_deg: 0  # stick sensor mounting angle
  alpha3_deg: 0  # bucket sensor mounting angle
  bucket_tip_m: 1  # stick/bucket pin -> bucket tip [m]
  bucket_bottom_deg: 35  # pin->tip line -> bucket floor angle (measured on the bucket: the dig plans its rake with it)
sensors:  # inclinometers: phi_i = sign * reading(axis)
  boom:
    source_address: 0xE2  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: pitch  # pitch | roll: the axis in the arm plane
    sign: +1  # +1 | -1
    period_s: 0.01  # transmit period [s]
    rate_frame: false  # true | false: also sends ARI (PGN 61482)
    model: fused  # fused (accelerometer + gyro) | accelerometer (no gyro: reads acceleration as tilt)
  stick:
    source_address: 0xE3  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: pitch  # pitch | roll: the axis in the arm plane
    sign: +1  # +1 | -1
    period_s: 0.01  # transmit period [s]
    rate_frame: false  # true | false: also sends ARI (PGN 61482)
    model: fused  # fused (accelerometer + gyro) | accelerometer (no gyro: reads acceleration as tilt)
  bucket:
    source_address: 0xE4  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: roll  # pitch | roll: the axis in the arm plane
    sign: -1  # +1 | -1
    period_s: 0.01  # transmit period [s]
    rate_frame: false  # true | false: also sends ARI (PGN 61482)
    model: fused  # fused (accelerometer + gyro) | accelerometer (no gyro: reads acceleration as tilt)
  cab:
    source_address: 0xE5  # J1939 source address, 0..253
    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)
    axis: pitch  # pitch | roll: the axis in the arm plane
    sign: +1  # +1 | -1
    period_s: 0.01  # transmit period [s]
    rate_frame: false  # true | false: also sends ARI (PGN 61482)
    model: fused  # fused (accelerometer + gyro) | accelerometer (no gyro: reads acceleration as tilt)
limits:  # soft limits, enforced in every mode
  joints:  # theta convention of exc/core/arm_model.hpp
    boom:
      min_deg: -39  # lower soft limit
      max_deg: 58  # upper soft limit
      max_speed_rad_s: 1  # max |omega| [rad/s]
      stop_margin_deg: 1  # the limiter stops the joint this far inside its soft limits [deg]
      deceleration_rad_s2: 5.03  # deceleration once the valve has closed (stopping distance w T + w^2 / 2a) [rad/s^2]
    stick:
      min_deg: 32  # lower soft limit
      max_deg: 139  # upper soft limit
      max_speed_rad_s: 1.2  # max |omega| [rad/s]
      stop_margin_deg: 1  # the limiter stops the joint this far inside its soft limits [deg]
      deceleration_rad_s2: 8  # deceleration once the valve has closed (stopping distance w T + w^2 / 2a) [rad/s^2]
    bucket:
      min_deg: -44  # lower soft limit
      max_deg: 105  # upper soft limit
      max_speed_rad_s: 2.5  # max |omega| [rad/s]
      stop_margin_deg: 1  # the limiter stops the joint this far inside its soft limits [deg]
      deceleration_rad_s2: 12  # deceleration once the valve has closed (stopping distance w T + w^2 / 2a) [rad/s^2]
  workspace:  # bucket tip box in S0
    z_min_m: -4  # depth floor [m]
    z_max_m: 5  # ceiling [m]
    x_min_m: 1  # near virtual wall [m]
    x_max_m: 7  # far virtual wall [m]
  efence:  # site e-fence on tip and stick end in S0, every mode
    enabled: false  # true | false
    depth_floor_m: -4  # depth floor [m]
    height_ceiling_m: 5  # height ceiling [m]
    near_wall_m: 2  # near virtual wall [m]
    far_wall_m: 9.5  # far virtual wall [m]
    band_m: 0.3  # slow-down band inside each fence [m]
    stop_margin_m: 0.12  # the limiter stops tip and stick end this far inside each fence [m]
    deceleration_m_s2: 6  # deceleration once the valves have closed (stopping distance v T + v^2 / 2a) [m/s^2]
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
    mode_hz: 1.6  # the boom's ringing after a stop, with closed valves (docs/SAFETY.md) [Hz]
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
  velocity:  # Eq. (11)-(12): normalised velocity error (omega_d - omega) / |omega_m(theta)| -> a correction of the normalised demand, through v_n^-1 with the feedforward
    boom:
      kp_per_normalised: 0.125  # proportional gain [per unit normalised velocity]
      ki_per_normalised_s: 0.873  # integral gain [1 / (unit normalised velocity s)]
      kd_s_per_normalised: 0  # derivative gain [s / unit normalised velocity]
      output_min: -0.5  # lower output clamp [unit normalised velocity; duty for PID alone]
      output_max: 0.5  # upper output clamp [unit normalised velocity; duty for PID alone]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp_per_normalised: 0.796  # proportional gain [per unit normalised velocity]
      ki_per_normalised_s: 6.64  # integral gain [1 / (unit normalised velocity s)]
      kd_s_per_normalised: 0  # derivative gain [s / unit normalised velocity]
      output_min: -0.8  # lower output clamp [unit normalised velocity; duty for PID alone]
      output_max: 0.8  # upper output clamp [unit normalised velocity; duty for PID alone]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp_per_normalised: 0.948  # proportional gain [per unit normalised velocity]
      ki_per_normalised_s: 8.62  # integral gain [1 / (unit normalised velocity s)]
      kd_s_per_normalised: 0  # derivative gain [s / unit normalised velocity]
      output_min: -0.6  # lower output clamp [unit normalised velocity; duty for PID alone]
      output_max: 0.6  # upper output clamp [unit normalised velocity; duty for PID alone]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  velocity_pid:  # PID alone (the paper's comparison, Eq. (11) without feedforward): normalised velocity error -> duty; all gains 0 = use gains.velocity (exc-bench velocity, four commissioned plants: tuned as a plain PID, not the FF-PID's correction gains)
    boom:
      kp_duty_per_normalised: 0.05  # proportional gain [duty per unit normalised velocity]
      ki_duty_per_normalised_s: 0.349  # integral gain [duty / (unit normalised velocity s)]
      kd_duty_s_per_normalised: 0  # derivative gain [duty s / unit normalised velocity]
      output_min: -1  # lower duty clamp [duty]
      output_max: 1  # upper duty clamp [duty]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp_duty_per_normalised: 0.318  # proportional gain [duty per unit normalised velocity]
      ki_duty_per_normalised_s: 2.66  # integral gain [duty / (unit normalised velocity s)]
      kd_duty_s_per_normalised: 0  # derivative gain [duty s / unit normalised velocity]
      output_min: -1  # lower duty clamp [duty]
      output_max: 1  # upper duty clamp [duty]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp_duty_per_normalised: 0.379  # proportional gain [duty per unit normalised velocity]
      ki_duty_per_normalised_s: 3.45  # integral gain [duty / (unit normalised velocity s)]
      kd_duty_s_per_normalised: 0  # derivative gain [duty s / unit normalised velocity]
      output_min: -1  # lower duty clamp [duty]
      output_max: 1  # upper duty clamp [duty]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  velocity_lead:  # FF-PID's spool-lag compensation (beyond the paper): the feedforward's opening overdriven through a first-order spool model; off on the boom, whose 1.6 Hz ringing the sharper start and brake excite
    boom:
      enabled: false  # true | false
      lag_s: 0  # spool time constant, 0 = velocity_estimate.valves lag_s [s]
      target_s: 0.03  # time constant the compensated spool follows with [s]
      release: 0.01  # |modelled opening| below which a stop is zero duty
    stick:
      enabled: true  # true | false
      lag_s: 0  # spool time constant, 0 = velocity_estimate.valves lag_s [s]
      target_s: 0.03  # time constant the compensated spool follows with [s]
      release: 0.01  # |modelled opening| below which a stop is zero duty
    bucket:
      enabled: true  # true | false
      lag_s: 0  # spool time constant, 0 = velocity_estimate.valves lag_s [s]
      target_s: 0.03  # time constant the compensated spool follows with [s]
      release: 0.01  # |modelled opening| below which a stop is zero duty
  velocity_edge:  # FF-PID's learnt dead-zone edge and hysteresis inverse (beyond the paper): the boom's slow motion (line tracking, the grade) crosses its valve's edge and play; not measured on stick and bucket (off); on the boom at the gain rule's values (the identified play), its play inverse off in Cartesian teleop (there it let the tip cross the e-fence by 0.012 m in efence_test and bent the rectangle)
    boom:
      gain_per_s: 1  # learning rate, 0 = off [duty/(n.v. s)]
      band: 0.05  # largest |offset| [duty]
      max_fraction: 0.25  # learn while |omega_d| <= this fraction of |omega_m|
      settle_s: 0.3  # not within this long of a start or reversal [s]
      hysteresis: 0.0413  # the pilot's play the duty is corrected for, 0 = off [duty]
    stick:
      gain_per_s: 0  # learning rate, 0 = off [duty/(n.v. s)]
      band: 0.05  # largest |offset| [duty]
      max_fraction: 0.25  # learn while |omega_d| <= this fraction of |omega_m|
      settle_s: 0.3  # not within this long of a start or reversal [s]
      hysteresis: 0  # the pilot's play the duty is corrected for, 0 = off [duty]
    bucket:
      gain_per_s: 0  # learning rate, 0 = off [duty/(n.v. s)]
      band: 0.05  # largest |offset| [duty]
      max_fraction: 0.25  # learn while |omega_d| <= this fraction of |omega_m|
      settle_s: 0.3  # not within this long of a start or reversal [s]
      hysteresis: 0  # the pilot's play the duty is corrected for, 0 = off [duty]
  velocity_dither:  # FF-PID's low-speed dither at the dead-zone edge (beyond the paper): a corrected demand slower than the on-level's model speed is sent as pulses between an off-level (dead zone - off_margin) and an on-level (dead zone + margin), density = demand / on-level speed; rule: margin = h, off_margin = 2 h, h the pilot's play (the class figure 0.04 until the valves' hysteresis is identified), min_on_s = 0
    boom:
      margin: 0.0413  # on-level beyond the fitted dead zone, 0 = off [duty]
      off_margin: 0.0826  # off-level this far inside the dead zone (>= it: 0) [duty]
      min_on_s: 0  # shortest on-pulse, 0 = one control period [s]
    stick:
      margin: 0.0388  # on-level beyond the fitted dead zone, 0 = off [duty]
      off_margin: 0.0775  # off-level this far inside the dead zone (>= it: 0) [duty]
      min_on_s: 0  # shortest on-pulse, 0 = one control period [s]
    bucket:
      margin: 0.0412  # on-level beyond the fitted dead zone, 0 = off [duty]
      off_margin: 0.0823  # off-level this far inside the dead zone (>= it: 0) [duty]
      min_on_s: 0  # shortest on-pulse, 0 = one control period [s]
  trajectory:  # Eq. (13): position error [rad] -> velocity [rad/s]
    boom:
      kp: 3.49  # proportional gain [1/s] (2 before the hold-instead-of-reversing, docs/CONTROL.md)
      ki: 0  # integral gain
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp: 3.49  # proportional gain [1/s] (2 before the hold-instead-of-reversing, docs/CONTROL.md)
      ki: 0  # integral gain
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp: 3.49  # proportional gain [1/s] (2 before the hold-instead-of-reversing, docs/CONTROL.md)
      ki: 0  # integral gain
      kd: 0  # derivative gain
      output_min: -0.5  # lower output clamp [rad/s]
      output_max: 0.5  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  bucket_lock:  # Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]
    kp: 9.42  # proportional gain
    ki: 0  # integral gain
    kd: 0  # derivative gain
    output_min: -1  # lower output clamp [rad/s]
    output_max: 1  # upper output clamp [rad/s]
    anti_windup: conditional_integration  # none | conditional_integration | back_calculation
    tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  cartesian:  # Eq. (14): Cartesian teleop's joint position error [rad] -> velocity [rad/s]; hand-tuned (exc-fit-joints derives them from the model)
    boom:
      kp: 3.49  # proportional gain
      ki: 0  # integral gain
      kd: 0  # derivative gain
      output_min: -0.3  # lower output clamp [rad/s]
      output_max: 0.3  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    stick:
      kp: 3.49  # proportional gain
      ki: 0  # integral gain
      kd: 0  # derivative gain
      output_min: -0.3  # lower output clamp [rad/s]
      output_max: 0.3  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
    bucket:
      kp: 3.49  # proportional gain
      ki: 0  # integral gain
      kd: 0  # derivative gain
      output_min: -0.4  # lower output clamp [rad/s]
      output_max: 0.4  # upper output clamp [rad/s]
      anti_windup: conditional_integration  # none | conditional_integration | back_calculation
      tracking_gain_per_s: 0  # back-calculation kb, 0 = ki/kp [1/s]
  task:  # dig/grade controller: joint position error [rad] -> velocity correction [rad/s]
    boom:
      kp_per_s: 3.23  # position feedback [1/s]
      ki_per_s2: 2.61  # its integral (soil loads, gravity) [1/s^2]
    stick:
      kp_per_s: 3.23  # position feedback [1/s]
      ki_per_s2: 2.61  # its integral (soil loads, gravity) [1/s^2]
    bucket:
      kp_per_s: 3.23  # position feedback [1/s]
      ki_per_s2: 2.61  # its integral (soil loads, gravity) [1/s^2]
safety:  # supervisor thresholds
  sensor_stale_periods: 2.5  # stale after this many sensor periods without a frame [periods]
  max_sensor_rate_rad_s: 4  # implausible joint rate [rad/s]; a link sensor may see the sum of its joints
  max_jump_deg: 8.6  # implausible step between frames
  frozen_time_s: 0.5  # unchanged while moving -> frozen [s]
  misreading_time_s: 1  # an accelerometer-only sensor may read implausibly this long while the arm moves and after [s]
  teleop_timeout_s: 0.2  # teleop command too old -> stop [s]
  consecutive_overruns_fault: 2  # retired, no effect: late cycles are counted; plc.watchdog_s faults
plc:  # PLC link (PGN 0xFF10 command, 0xFF11 status)
  source_address: 0x21  # the PLC's J1939 source address
  daemon_address: 0x27  # our source address on command frames
  command_period_s: 0.01  # command frame period [s]
  status_timeout_s: 0.1  # no status this long -> fault [s]
  watchdog_s: 0.05  # the PLC's command watchdog: commands further apart -> fault [s]
velocity_estimate:  # the joint velocity estimate control feeds back
  kind: kalman  # slope (least squares over the samples) | kalman (model-based, Eq. (9) through the valves)
  valves:  # valve chain timing the Kalman estimate models (nominal: calibration comes later)
    boom:
      dead_time_s: 0.03  # command frame -> spool moves [s]
      lag_s: 0.08  # spool first-order time constant [s]
      positive:  # duty > 0 (theta up)
        dead_time_s: 0.04376313518343401  # command frame -> first motion [s]
        lag_s: 0.07585322870666356  # spool first-order time constant [s]
        hysteresis: 0.04129760776696352  # pilot play, full width [duty]
        deadzone: 0.23774974805984878  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0.00015234953784015737  # edge's spread over the postures and loads measured
      negative:  # duty < 0 (theta down)
        dead_time_s: 0.04242018279599347  # command frame -> first motion [s]
        lag_s: 0.12327214366904365  # spool first-order time constant [s]
        hysteresis: 0.03767674427682495  # pilot play, full width [duty]
        deadzone: 0.22245061283244322  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0.0001600614180554405  # edge's spread over the postures and loads measured
    stick:
      dead_time_s: 0.03  # command frame -> spool moves [s]
      lag_s: 0.08  # spool first-order time constant [s]
      positive:  # duty > 0 (theta up)
        dead_time_s: 0.06021557847357705  # command frame -> first motion [s]
        lag_s: 0.06202238424866958  # spool first-order time constant [s]
        hysteresis: 0.03875157783833788  # pilot play, full width [duty]
        deadzone: 0.24726925641870368  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0.002897304443696347  # edge's spread over the postures and loads measured
      negative:  # duty < 0 (theta down)
        dead_time_s: 0.07069134387579586  # command frame -> first motion [s]
        lag_s: 0.03630066969731035  # spool first-order time constant [s]
        hysteresis: 0.03683718968599961  # pilot play, full width [duty]
        deadzone: 0.2412750821481337  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0.0016252463079058643  # edge's spread over the postures and loads measured
    bucket:
      dead_time_s: 0.03  # command frame -> spool moves [s]
      lag_s: 0.08  # spool first-order time constant [s]
      positive:  # duty > 0 (theta up)
        dead_time_s: 0.05696268810491661  # command frame -> first motion [s]
        lag_s: 0.052138215534108925  # spool first-order time constant [s]
        hysteresis: 0.03986350925178671  # pilot play, full width [duty]
        deadzone: 0.2070534955418648  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0.0003332484481274045  # edge's spread over the postures and loads measured
      negative:  # duty < 0 (theta down)
        dead_time_s: 0.05655463071621242  # command frame -> first motion [s]
        lag_s: 0.053752696878959144  # spool first-order time constant [s]
        hysteresis: 0.041157188319053656  # pilot play, full width [duty]
        deadzone: 0.24373464249379156  # edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)
        deadzone_span: 0.0027876057411852506  # edge's spread over the postures and loads measured
  noise:  # the Kalman estimate's measurement and process noise
    angle_noise_deg: 0.01432394487827058  # an angle sample's std dev (sensor noise and quantisation)
    accel_noise: 0.5  # omega's process noise density (the joint model's error) [rad/s^2/sqrt(Hz)]
