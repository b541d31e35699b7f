# XCMG XE75D, 7 t class: the paper's small machine, as the simulator's TRUTH.
# Geometry: the 20 t class reference pins (as in ze205e.yaml) scaled by 0.65, with the
# published boom (~3.7 m) and stick (~1.95 m); one boom cylinder. Units and frames: ze205e.yaml.
plant:
  name: xe75d
  description: XCMG XE75D (7 t), designed to published lengths and stroke times
geometry:
  boom_foot_world_m: [0.10, 1.30]
  boom_length_m: 3.70
  stick_length_m: 1.95
  boom_cylinder_base_m: [0.065, -0.5525]
  boom_cylinder_rod_m: [1.625, -0.065]
  stick_cylinder_base_m: [2.015, 0.65]
  stick_cylinder_rod_m: [-0.5525, 0.195]
  bucket_cylinder_base_m: [0.2275, 0.3575]
  rocker_pivot_m: [1.625, 0.0]
  rocker_length_m: 0.52
  coupler_length_m: 0.4875
  bucket_link_radius_m: 0.325
  bucket_link_angle_deg: 110
  bucket_tip_radius_m: 0.955
  bucket_bottom_deg: 35
links:
  boom: {mass_kg: 450, com_m: [1.70, 0.20], inertia_kgm2: 520}
  stick: {mass_kg: 250, com_m: [0.60, 0.03], inertia_kgm2: 130}
  bucket: {mass_kg: 230, com_m: [0.42, 0.10], inertia_kgm2: 40}
cylinders:
  boom: {bore_m: 0.110, rod_m: 0.070, length_min_m: 1.235, length_max_m: 2.0995, count: 1,
         dead_volume_m3: 1.0e-3, coulomb_friction_n: 2000, viscous_friction_ns_m: 1.0e4, leakage_m3_s_pa: 5.0e-14}
  stick: {bore_m: 0.095, rod_m: 0.065, length_min_m: 1.365, length_max_m: 2.3335, count: 1,
          dead_volume_m3: 8.0e-4, coulomb_friction_n: 1500, viscous_friction_ns_m: 8.0e3, leakage_m3_s_pa: 5.0e-14}
  bucket: {bore_m: 0.085, rod_m: 0.055, length_min_m: 0.994, length_max_m: 1.805, count: 1,
           dead_volume_m3: 6.0e-4, coulomb_friction_n: 1200, viscous_friction_ns_m: 6.0e3, leakage_m3_s_pa: 5.0e-14}
valves:
  boom: {deadzone_pos: 0.24, deadzone_neg: 0.22, hysteresis: 0.04, spool_tau_s: 0.07, dead_time_s: 0.025,
         flow_extend_m3_s: 2.6e-3, flow_retract_m3_s: 1.7e-3, meter_out_dp_extend_pa: 1.0e6,
         meter_out_dp_retract_pa: 4.0e6, opening_exponent: 1.3,
         regeneration: 0.6}                # boom-down regeneration: bore oil refills the rod side
  stick: {deadzone_pos: 0.25, deadzone_neg: 0.24, hysteresis: 0.04, spool_tau_s: 0.07, dead_time_s: 0.025,
          flow_extend_m3_s: 2.4e-3, flow_retract_m3_s: 1.45e-3, meter_out_dp_extend_pa: 1.2e6,
          meter_out_dp_retract_pa: 1.2e6, opening_exponent: 1.3}
  bucket: {deadzone_pos: 0.21, deadzone_neg: 0.245, hysteresis: 0.04, spool_tau_s: 0.06, dead_time_s: 0.030,
           flow_extend_m3_s: 1.5e-3, flow_retract_m3_s: 1.2e-3, meter_out_dp_extend_pa: 1.0e6,
           meter_out_dp_retract_pa: 1.0e6, opening_exponent: 1.2}
hydraulics:
  pump_flow_max_m3_s: 2.6e-3              # ~156 L/min
  pump_power_w: 4.0e4
  pump_efficiency: 0.85
  standby_pressure_pa: 2.0e6
  relief_pressure_pa: 28.0e6
  ls_margin_pa: 2.2e6
  bulk_modulus_pa: 1.0e9                # oil + hose expansion, at high pressure
  tank_pressure_pa: 0.2e6
  air_fraction: 0.002                # entrained air at 1 bar: beta falls at low pressure
  line_loss_pa: 0.5e6                   # work-port line drop at its largest flow
  # The valve block's port valves on every work port (docs/PLANT.md): port reliefs 8 % above the
  # main relief, make-up checks from the return line, the seat leakage of the pair.
  port_relief_ratio: 1.08
  port_relief_override: 0.10          # the relief passes its port's rated flow 10 % above cracking
  makeup_cracking_pa: 0.03e6          # opens 0.03 MPa below tank
  makeup_dp_pa: 0.1e6                 # 0.1 MPa more at the port's rated flow
  port_valve_leakage_m3_s_pa: 0.0      # poppet seats: leak-free when new
sensors:
  boom: {address: 0xE2, axis: pitch, sign: 1, alpha_deg: -1.2, position_m: [2.00, 0.30],
         bias_deg: -0.02, other_axis_deg: 0.10, phase_ms: 0.9}
  stick: {address: 0xE3, axis: pitch, sign: 1, alpha_deg: 2.4, position_m: [0.70, 0.16],
          bias_deg: 0.03, other_axis_deg: -0.15, phase_ms: 4.4}
  bucket: {address: 0xE4, axis: roll, sign: -1, alpha_deg: -2.0, position_m: [0.26, 0.22],
           bias_deg: 0.02, other_axis_deg: 0.07, phase_ms: 7.2}
  cab: {address: 0xE5, axis: pitch, sign: 1, alpha_deg: 0.0, position_m: [-0.50, 0.40],
        bias_deg: -0.01, other_axis_deg: -0.04, phase_ms: 2.5}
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
  x_min_m: 2.0                       # soil from 2 m in front of C (S0 x) ...
  length_m: 5.5                      # ... over 5.5 m (beyond the reach)
  resolution_m: 0.02
  unit_weight_n_m3: 18000            # medium clay loam, bank (1.83 t/m^3)
  cohesion_pa: 12000
  friction_angle_deg: 28
  tool_friction_deg: 18
  adhesion_pa: 5000
  surcharge_pa: 0
  swell_factor: 1.25
  repose_angle_deg: 35
  bucket_width_m: 0.70               # the 0.28 m^3 bucket of a 7-8 t machine
  bucket_capacity_m3: 0.28           # heaped (SAE J296)
  load_com_m: [0.48, 0.16]           # bucket frame
  dump_begin_deg: 90
  dump_end_deg: 30
  cutting_n_per_m: 6.0e4             # model: tip only
  bearing_n_per_m: 1.2e5
  damping_ns_per_m2: 6.0e4
simulation:
  timestep_s: 0.001
  hydraulic_substeps: 4
  initial_theta_deg: [20, 100, 60]
