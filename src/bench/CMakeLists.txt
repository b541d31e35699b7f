# exc-bench: the product's figures measured in simulation (docs/OVERVIEW.md "exc-bench output"). A
# product tool, built with or without BUILD_TESTING; its tests live in test/bench.
find_package(CLI11 CONFIG REQUIRED)         # the command line, through exc_cli (src/cli)
find_package(nlohmann_json 3 REQUIRED)      # the JSON of report.cpp

# Everything but main(): the experiments, the report, commissioning, the figures' lower bounds.
# A library so that test/bench's unit tests link the very code the program runs.
add_library(exc_bench STATIC
  report.cpp
  bounds.cpp
  exp_sim_speed.cpp
  exp_stroke_times.cpp
  exp_pwm_sweep.cpp
  exp_estimator.cpp
  exp_sensor_dynamics.cpp
  exp_joint_teleop_step.cpp
  exp_safety_latency.cpp
  exp_plant_realism.cpp
  exp_velocity.cpp
  exp_trajectory.cpp
  exp_teleop.cpp
  exp_bucket_lock.cpp
  exp_soak.cpp
  teleop_run.cpp
  exp_dig.cpp
  exp_grade.cpp
  exp_commission.cpp
  exp_calibration.cpp
  exp_generalization.cpp
  exp_realtime.cpp
)
target_include_directories(exc_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(exc_bench PRIVATE
  EXC_SOURCE_DIR="${EXC_SOURCE_DIR}"
  EXC_BENCH_MACHINE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/machines"
  EXC_BENCH_PLOT_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/plot_results.py")
target_link_libraries(exc_bench PUBLIC exc_rig exc_daemon exc_sim exc_control exc_core exc_can
                      nlohmann_json::nlohmann_json PRIVATE exc_cli exc_options)

add_executable(exc-bench bench_main.cpp)
target_compile_definitions(exc-bench PRIVATE
  EXC_SOURCE_DIR="${EXC_SOURCE_DIR}"
  EXC_BENCH_MACHINE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/machines"
  EXC_BENCH_PLOT_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/plot_results.py")
target_link_libraries(exc-bench PRIVATE exc_bench exc_rig exc_daemon exc_sim exc_control exc_core exc_can exc_cli
                      nlohmann_json::nlohmann_json exc_options)
install(TARGETS exc-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS plot_results.py DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord)
