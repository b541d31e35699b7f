# exc-bench's tests (the program is src/bench): smoke runs of its experiments, the figures judged
# by the plants' truth, the figure baseline, and unit tests of its aggregation and bounds. Added by
# test/CMakeLists.txt, so BUILD_TESTING is on here.
if(BUILD_TESTING)
  # Smoke test: a short sim_speed run must write a JSON object with the documented keys. No timing
  # is asserted (the machine is shared); check_bench_json.py fails on a missing key or bad JSON.
  find_program(EXC_BENCH_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT EXC_BENCH_PYTHON)
    find_program(EXC_BENCH_PYTHON NAMES python3 REQUIRED)
  endif()
  add_test(NAME exc_bench_sim_speed_smoke
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DPYTHON=${EXC_BENCH_PYTHON}
                   -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.py
                   -DJSON=${CMAKE_CURRENT_BINARY_DIR}/sim_speed_smoke.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.cmake)
  set_tests_properties(exc_bench_sim_speed_smoke PROPERTIES LABELS bench TIMEOUT 120)
  # The realtime experiment, 3 s: the paced daemon with the plant on its thread, under its own load.
  add_test(NAME exc_bench_realtime_smoke
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DPYTHON=${EXC_BENCH_PYTHON}
                   -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.py
                   -DJSON=${CMAKE_CURRENT_BINARY_DIR}/realtime_smoke.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/realtime_smoke.cmake)
  set_tests_properties(exc_bench_realtime_smoke PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 120)
  # The JSON metric names the velocity, trajectory and estimator figures are published under, produced by the five experiments that report them.
  add_test(NAME exc_bench_metric_names
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DPYTHON=${EXC_BENCH_PYTHON}
                   -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.py
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/metric_names_test.cmake)
  set_tests_properties(exc_bench_metric_names PROPERTIES LABELS bench TIMEOUT 900)
  # The figure baseline: the checker's own cases, then the repository's results against their
  # baseline (a headline figure made worse fails unless docs/results/trades.json records the trade).
  add_test(NAME exc_bench_figure_baseline_checker
           COMMAND ${EXC_BENCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_figure_baseline_test.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/check_figure_baseline.py)
  set_tests_properties(exc_bench_figure_baseline_checker PROPERTIES LABELS bench TIMEOUT 60)
  add_test(NAME exc_bench_figure_baseline
           COMMAND ${EXC_BENCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_figure_baseline.py ${PROJECT_SOURCE_DIR}/docs)
  set_tests_properties(exc_bench_figure_baseline PROPERTIES LABELS bench TIMEOUT 60)
  # generalization's aggregation (median, worst and its seed, per soil, failures counted and named).
  exc_add_test(exc_bench_generalization_test
    SOURCES generalization_test.cpp
    LIBS exc_bench
    LABELS bench sim)
  # The figures' lower bounds (bounds.hpp): known valve model in, bound out, monotone in dead time and lag.
  exc_add_test(exc_bench_bounds_test
    SOURCES bounds_test.cpp
    LIBS exc_bench
    LABELS bench)
  # The CI-sized generalization run: three unseen members, every headline experiment; checks
  # the gen_ metric names (figures are not judged: goals, not thresholds).
  add_test(NAME exc_bench_generalization_smoke
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DPYTHON=${EXC_BENCH_PYTHON}
                   -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.py
                   -DJSON=${CMAKE_CURRENT_BINARY_DIR}/generalization_smoke.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/generalization_smoke.cmake)
  set_tests_properties(exc_bench_generalization_smoke PROPERTIES LABELS bench TIMEOUT 1800)
  # Slow lines at the boom's dead-zone edge on two family members (not the tuning set's), by the truth.
  # Both have fused inclinometers: the test is the velocity stage's at the edge, not the sensors'
  # (family:2's line: 0.047 m with the dither off, 0.034 m on; family:5: 0.057 / 0.031 m).
  add_test(NAME exc_bench_slow_line_at_the_edge
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   "-DSEEDS=2;5"
                   -DLINES=horizontal
                   -DBOUND=0.045
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/slow_line_test.cmake)
  set_tests_properties(exc_bench_slow_line_at_the_edge PROPERTIES LABELS "bench;control" TIMEOUT 300)
  # A path the rest pose cannot draw inside the limits is placed where it can (family:60, 5 t: the
  # 0.8 m line ran its stick into the limit and was not drawn at all), then judged by the truth.
  add_test(NAME exc_bench_trajectory_inside_the_limits
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   -DSEEDS=60
                   "-DLINES=horizontal;vertical"
                   -DBOUND=0.05
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/slow_line_test.cmake)
  set_tests_properties(exc_bench_trajectory_inside_the_limits PROPERTIES LABELS "bench;control" TIMEOUT 300)
  # The dig's fill and cycle in stiff clay on two family members (not the tuning set's), by the truth.
  add_test(NAME exc_bench_dig_fill_stiff_clay
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   "-DSEEDS=28;5"
                   -DFILL=0.8
                   -DCYCLE=13.0
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/dig_fill_test.cmake)
  set_tests_properties(exc_bench_dig_fill_stiff_clay PROPERTIES LABELS "bench;tasks" TIMEOUT 300)
  # The grade on two commissioned plants, by the truth (the boom's turn through its play).
  add_test(NAME exc_bench_grade_plants
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   "-DPLANTS=ze205e;family:13"
                   -DRMS=0.021
                   -DMAX=0.046
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/grade_plants_test.cmake)
  set_tests_properties(exc_bench_grade_plants PROPERTIES LABELS "bench;tasks" TIMEOUT 300)
  # Accelerometer-only inclinometers: a member that drew them, commissioned and run, by the truth.
  add_test(NAME exc_bench_accelerometer_line
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   -DSEED=4
                   -DTIP_BOUND=0.015
                   -DLINE_BOUND=0.5
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/accelerometer_line_test.cmake)
  set_tests_properties(exc_bench_accelerometer_line PROPERTIES LABELS "bench;control" TIMEOUT 300)
  # The dig on an accelerometer-only member (family:3, one the estimator's crossover was tuned on),
  # by the truth, with the dig-fill test's script: it must finish within CYCLE seconds a cycle and
  # fill at least FILL. With the moving arm's estimate corrected at the readings' own variance each
  # phase waited on an estimate that rang with the sensor's misreading (22.9 s a cycle, fill 0.69);
  # carried by the identified joint model (velocity_estimate.accelerometer_crossover_hz) 11.1 s.
  # The fill (0.50) is below the fused members' 0.8 goal (the depth rides on that estimate,
  # docs/SENSORS.md); FILL guards against a dig that no longer cuts.
  add_test(NAME exc_bench_accelerometer_dig
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:exc-bench>
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
                   -DSEEDS=3
                   -DCYCLE=15.0
                   -DFILL=0.4
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/dig_fill_test.cmake)
  set_tests_properties(exc_bench_accelerometer_dig PROPERTIES LABELS "bench;tasks" TIMEOUT 300)
  # Commissioning identifies the valves' timing: three plants judged by their truth.
  foreach(_plant ze205e family:7 family:11)
    string(REPLACE ":" "_" _tag ${_plant})
    add_test(NAME exc_bench_valve_timing_${_tag}
             COMMAND ${CMAKE_COMMAND}
                     -DBENCH=$<TARGET_FILE:exc-bench>
                     -DPYTHON=${EXC_BENCH_PYTHON}
                     -DPLANT=${_plant}
                     -DJSON=${CMAKE_CURRENT_BINARY_DIR}/valve_timing_${_tag}.json
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/valve_timing_test.cmake)
    set_tests_properties(exc_bench_valve_timing_${_tag} PROPERTIES LABELS "bench;calib" TIMEOUT 600)
  endforeach()
  add_test(NAME exc_bench_rejects_unknown_experiment COMMAND exc-bench no_such_experiment)
  set_tests_properties(exc_bench_rejects_unknown_experiment PROPERTIES LABELS bench WILL_FAIL TRUE)
endif()
