# The published JSON metric names: runs `exc-bench velocity | trajectory | teleop | bucket_lock |
# estimator --json` (the shipped machine file, no commissioning: names, not figures) and checks each
# JSON with check_bench_json.py for every name the metric contract lists. ffpid_stick_settling_time_s is
# written as null when the step does not settle within 5 % inside the run (n/a), so its presence is
# checked by the script's key rules only, not as a finite number.
set(_ff_pid "")
foreach(_mode ff pid ffpid)
  foreach(_joint boom stick bucket)
    foreach(_sig steps periodic)
      list(APPEND _ff_pid ${_mode}_${_joint}_mean_abs_error_${_sig}_rad_s)
    endforeach()
  endforeach()
endforeach()
set(_names_velocity ${_ff_pid} ffpid_stick_rise_time_s ffpid_stick_steady_state_error_rad_s)
set(_names_trajectory line_horizontal_max_tip_error_m line_vertical_max_tip_error_m letters_max_tip_error_m)
set(_names_teleop rectangle_mean_tip_error_m)
set(_names_bucket_lock bucket_lock_slow_mean_error_deg bucket_lock_slow_max_error_deg
    bucket_lock_fast_mean_error_deg bucket_lock_fast_max_error_deg)
set(_names_estimator boom_omega_rms_error_rad_s stick_omega_rms_error_rad_s bucket_omega_rms_error_rad_s
    boom_omega_lag_s stick_omega_lag_s bucket_omega_lag_s)
foreach(_exp velocity trajectory teleop bucket_lock estimator)
  set(_json ${OUT_DIR}/metric_names_${_exp}.json)
  file(REMOVE ${_json})
  execute_process(COMMAND ${BENCH} ${_exp} --json ${_json} RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "exc-bench ${_exp} exited with ${rc}")
  endif()
  execute_process(COMMAND ${PYTHON} ${CHECK} ${_json} ${_exp} ${_names_${_exp}} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "exc-bench ${_exp}: a published metric name is missing")
  endif()
endforeach()
