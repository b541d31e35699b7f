# Runs `exc-bench sim_speed --duration 2 --json JSON` and checks the JSON with check_bench_json.py.
file(REMOVE ${JSON})
execute_process(COMMAND ${BENCH} sim_speed --duration 2 --json ${JSON} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench sim_speed exited with ${rc}")
endif()
execute_process(COMMAND ${PYTHON} ${CHECK} ${JSON} sim_speed
                        plant_realtime_factor daemon_plant_realtime_factor
                        loop_cycle_mean_s loop_cycle_p99_s loop_cycle_max_s
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench JSON check failed")
endif()
