# Zoomlion ZE205E-10, 25 t class: the paper's large machine, as the simulator's TRUTH.
# The daemon's belief lives in config/machines/ (nominal boom 5.7 m, stick 2.925 m, no offsets);
# calibration has to find the true lengths and the sensor mounting offsets below.
# Units are in the key names (_m, _kg, _pa, _m3_s, _s, _ms, _deg, ...); no suffix = dimensionless.
# Frames and the key rules: sim/include/exc/sim/plant_config.hpp.
# Pin coordinates are not published by any maker: designed from published 20 t figures to
# match the published lengths, cylinder sizes and working envelope.
plant:
  name: ze205e
  description: Zoomlion ZE205E-10 (25 t), true geometry after the paper's calibration
geometry:
  boom_foot_world_m: [0.15, 2.00]      # C, from the swing axis on the ground
  boom_length_m: 5.746                 # true l1 (published 5.7)
  stick_length_m: 2.938                # true l2 (published 2.925)
  boom_cylinder_base_m: [0.10, -0.85]  # A, relative to C, chassis frame
  boom_cylinder_rod_m: [2.50, -0.10]   # B, boom frame
  stick_cylinder_base_m: [3.10, 1.00]  # D, boom frame
  stick_cylinder_rod_m: [-0.85, 0.30]  # E, stick frame
  bucket_cylinder_base_m: [0.35, 0.55] # I, stick frame
  rocker_pivot_m: [2.438, 0.0]         # K, stick frame (0.5 m before G)
  rocker_length_m: 0.80                # K-J (longer links keep the moment arm near full
  coupler_length_m: 0.75               # J-L  curl, so the dump starts below ~2.3 rad/s)
  bucket_link_radius_m: 0.50           # G-L
  bucket_link_angle_deg: 110         # G-L direction in the bucket frame
  bucket_tip_radius_m: 1.47            # G-tip
  bucket_bottom_deg: 35
links:                               # com in the link frame, inertia about the com (pin axis)
  boom: {mass_kg: 1500, com_m: [2.60, 0.30], inertia_kgm2: 4000}
  stick: {mass_kg: 850, com_m: [0.90, 0.05], inertia_kgm2: 1000}
  bucket: {mass_kg: 800, com_m: [0.65, 0.15], inertia_kgm2: 300}
cylinders:                           # bore, rod diameter; pin-to-pin lengths; per-machine totals
  boom: {bore_m: 0.120, rod_m: 0.085, length_min_m: 1.90, length_max_m: 3.23, count: 2,
         dead_volume_m3: 3.0e-3, coulomb_friction_n: 6000, viscous_friction_ns_m: 1.0e5, leakage_m3_s_pa: 1.0e-13}
  stick: {bore_m: 0.140, rod_m: 0.100, length_min_m: 2.10, length_max_m: 3.59, count: 1,
          dead_volume_m3: 2.0e-3, coulomb_friction_n: 4000, viscous_friction_ns_m: 2.0e4, leakage_m3_s_pa: 1.0e-13}
  bucket: {bore_m: 0.120, rod_m: 0.085, length_min_m: 1.466, length_max_m: 2.716, count: 1,
           dead_volume_m3: 1.5e-3, coulomb_friction_n: 3000, viscous_friction_ns_m: 1.5e4, leakage_m3_s_pa: 1.0e-13}
valves:                              # deadzone_pos/neg: duty fraction where the spool opens
  boom: {deadzone_pos: 0.22, deadzone_neg: 0.18, hysteresis: 0.04, spool_tau_s: 0.09, dead_time_s: 0.030,
         flow_extend_m3_s: 8.0e-3, flow_retract_m3_s: 6.5e-3, meter_out_dp_extend_pa: 1.0e6,   # boom-down regeneration
         meter_out_dp_retract_pa: 3.0e6, opening_exponent: 1.3}
  stick: {deadzone_pos: 0.25, deadzone_neg: 0.21, hysteresis: 0.035, spool_tau_s: 0.08, dead_time_s: 0.025,
          flow_extend_m3_s: 7.0e-3, flow_retract_m3_s: 4.2e-3, meter_out_dp_extend_pa: 1.5e6,
          meter_out_dp_retract_pa: 1.5e6, opening_exponent: 1.3}
  bucket: {deadzone_pos: 0.19, deadzone_neg: 0.24, hysteresis: 0.04, spool_tau_s: 0.07, dead_time_s: 0.035,
           flow_extend_m3_s: 4.5e-3, flow_retract_m3_s: 3.1e-3, meter_out_dp_extend_pa: 1.0e6,
           meter_out_dp_retract_pa: 1.0e6, opening_exponent: 1.2}
hydraulics:
  pump_flow_max_m3_s: 8.0e-3              # 480 L/min (two pumps)
  pump_power_w: 1.45e5                 # hydraulic power the engine can give the pumps
  pump_efficiency: 0.9
  standby_pressure_pa: 2.0e6
  relief_pressure_pa: 34.3e6
  ls_margin_pa: 2.5e6
  bulk_modulus_pa: 1.0e9                # oil + hose expansion, at high pressure
  tank_pressure_pa: 0.2e6
  air_fraction: 0.001                # entrained air at 1 bar (well bled): beta falls at low pressure
  line_loss_pa: 0.6e6                   # work-port line drop at its largest flow
  # The valve block's port valves on every work port (docs/PLANT.md): port reliefs 8 % above the
  # main relief, make-up checks from the return line, the seat leakage of the pair.
  port_relief_ratio: 1.08
  port_relief_override: 0.10          # the relief passes its port's rated flow 10 % above cracking
  makeup_cracking_pa: 0.03e6          # opens 0.03 MPa below tank
  makeup_dp_pa: 0.1e6                 # 0.1 MPa more at the port's rated flow
  port_valve_leakage_m3_s_pa: 0.0      # poppet seats: leak-free when new
sensors:                             # alpha_deg is alpha_i of Eq. (1) (exc/core/arm_model.hpp)
  boom: {address: 0xE2, axis: pitch, sign: 1, alpha_deg: 2.1, position_m: [3.00, 0.45],
         bias_deg: 0.03, other_axis_deg: 0.12, phase_ms: 1.3}
  stick: {address: 0xE3, axis: pitch, sign: 1, alpha_deg: -1.4, position_m: [1.00, 0.25],
          bias_deg: -0.02, other_axis_deg: -0.08, phase_ms: 3.7}
  bucket: {address: 0xE4, axis: roll, sign: -1, alpha_deg: 3.0, position_m: [0.40, 0.35],
           bias_deg: 0.04, other_axis_deg: 0.20, phase_ms: 6.1}
  cab: {address: 0xE5, axis: pitch, sign: 1, alpha_deg: 0.0, position_m: [-0.80, 0.60],
        bias_deg: 0.01, other_axis_deg: 0.05, phase_ms: 8.6}
inclinometer: {rate_hz: 100, lpf_hz: 10, noise_deg: 0.01, quant_deg: 0.01, can_delay_ms: 5,
               dynamic_compensation: 0.9,   # accelerometer model only (0.9: the first plant's sensor)
               # a dynamic inclinometer, MEMS accelerometer + gyro fused inside the sensor
               # (docs/SENSORS.md); `model: accelerometer` with dynamic_compensation: 0 is the plain one.
               model: fused, crossover_hz: 0.1, output_lpf_hz: 20, accel_noise_ug_rthz: 60,
               gyro_arw_deg_rth: 0.2, gyro_bias_deg_s: 0.1, gyro_bias_instability_deg_h: 5,
               gyro_bias_tau_s: 100, bias_estimator_tau_s: 30, accel_reject_g: 0.1, innovation_limit_deg: 2,
               bias_update_max_rate_deg_s: 1.0, rate_frame: false}
soil:                                # docs/SOIL.md: model, equations, sources of these figures
  model: earthmoving                 # none | tip (the original tip force) | earthmoving
  surface_z_m: 0.0                   # flat initial surface, world z
  x_min_m: 3.0                       # soil from 3 m in front of C (S0 x) ...
  length_m: 9.0                      # ... over 9 m (beyond the 8.7 m reach)
  resolution_m: 0.02
  unit_weight_n_m3: 18000            # medium clay loam, bank (1.83 t/m^3)
  cohesion_pa: 12000
  friction_angle_deg: 28
  tool_friction_deg: 18
  adhesion_pa: 5000
  surcharge_pa: 0
  swell_factor: 1.25                 # loose 1.47 t/m^3
  repose_angle_deg: 35
  bucket_width_m: 1.20               # general-purpose 1.0 m^3 bucket of a 20 t machine
  bucket_capacity_m3: 1.00           # heaped (SAE J296)
  load_com_m: [0.75, 0.25]           # bucket frame
  dump_begin_deg: 90
  dump_end_deg: 30
  cutting_n_per_m: 2.0e5             # model: tip only
  bearing_n_per_m: 4.0e5
  damping_ns_per_m2: 2.0e5
simulation:
  timestep_s: 0.001
  hydraulic_substeps: 4
  initial_theta_deg: [20, 100, 60]
  plc_watchdog_ms: 50
  plc_status_period_ms: 20
