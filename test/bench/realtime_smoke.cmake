# Runs `exc-bench realtime --seconds 3 --json JSON` (the paced daemon, the plant on its thread, two
# busy processes beside it) and checks the JSON's figures with check_bench_json.py. No timing is
# asserted: the host is shared; the figures are reported, docs/RESULTS.md has the 60 s run's.
file(REMOVE ${JSON})
execute_process(COMMAND ${BENCH} realtime --seconds 3 --json ${JSON} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench realtime --seconds 3 exited with ${rc}")
endif()
execute_process(COMMAND ${PYTHON} ${CHECK} ${JSON} realtime
                        rt_cycle_lateness_p99_s rt_cycle_lateness_max_s rt_arrival_to_command_p99_s
                        rt_sensor_to_command_age_p99_s rt_late_cycles rt_faults ?planning_time_max_s
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench realtime JSON check failed")
endif()
