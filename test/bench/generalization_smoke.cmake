# Runs `exc-bench generalization --seeds 3 --json JSON` (three unseen family members, commissioned,
# every headline experiment) and checks the JSON's gen_ metric names with check_bench_json.py:
# the counts as finite numbers, every figure's median / worst / worst seed present (null when no
# member delivered it: a failure is then counted and named, which is a result, not a test error).
file(REMOVE ${JSON})
execute_process(COMMAND ${BENCH} generalization --seeds 3 --json ${JSON} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench generalization exited with ${rc}")
endif()
set(_figures grade_rms_deviation_m grade_max_deviation_m line_horizontal_max_tip_error_m
    line_vertical_max_tip_error_m letters_max_tip_error_m rectangle_mean_tip_error_m
    bucket_lock_slow_mean_error_deg bucket_lock_fast_mean_error_deg dig_cycle_time_s
    dig_bucket_fill_fraction pwm_error_p95 l1_error_m l2_error_m tip_error_mean_m commission_motion_s)
foreach(_joint boom stick bucket)
  foreach(_sig steps periodic)
    list(APPEND _figures ffpid_${_joint}_mean_abs_error_${_sig}_rad_s)
  endforeach()
endforeach()
foreach(_soil loam stiff_clay sand_gravel)
  list(APPEND _figures dig_cycle_time_s_${_soil} dig_bucket_fill_fraction_${_soil})
endforeach()
set(_names gen_plants gen_commission_failures gen_task_failures gen_timing_fit_refusals)
foreach(_f ${_figures})
  list(APPEND _names ?gen_${_f}_median ?gen_${_f}_worst ?gen_${_f}_worst_seed)
endforeach()
execute_process(COMMAND ${PYTHON} ${CHECK} ${JSON} generalization ${_names} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench generalization: a gen_ metric name is missing")
endif()
file(READ ${JSON} _text)
string(JSON _plants GET ${_text} metrics gen_plants)
string(JSON _n LENGTH ${_text} plants)
if(NOT _plants EQUAL 3 OR NOT _n EQUAL 3)
  message(FATAL_ERROR "exc-bench generalization: gen_plants ${_plants}, plants array ${_n} (3 wanted)")
endif()
