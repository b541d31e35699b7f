# excavatord: the loop runner, the PLC link, the pacer and the options (any build); closed-loop
# scenarios on the simulated excavator (lock-step, in-process), the allocation guard, the service
# test and the multi-process run (only with the simulator, -DEXC_WITH_SIM=ON).
exc_add_test(exc_daemon_test
  SOURCES
    loop_runner_test.cpp
    options_test.cpp
    plc_link_test.cpp
    pacer_test.cpp
  LIBS exc_daemon
  LABELS daemon)
# options_test.cpp also runs the program: --help, --version, exit codes.
target_compile_definitions(exc_daemon_test PRIVATE EXCAVATORD_EXE="$<TARGET_FILE:excavatord>"
                           EXC_PROJECT_VERSION="${PROJECT_VERSION}")
add_dependencies(exc_daemon_test excavatord)
# The session log of excavatord --log: formats, drops without waiting, rotation and the bound.
exc_add_test(exc_daemon_session_log_test SOURCES session_log_test.cpp LIBS exc_daemon LABELS daemon log)
# Angular-rate frames through the sensor front end, the estimator's rate health and the supervisor.
exc_add_test(exc_daemon_rate_frame_test SOURCES rate_frame_test.cpp LIBS exc_daemon LABELS daemon)

# The task state machine on its own (task_runner.hpp) and the task wire mapping (loop_mapping.hpp).
exc_add_test(exc_daemon_task_runner_test SOURCES task_runner_test.cpp LIBS exc_daemon LABELS daemon tasks)

if(EXC_WITH_SIM)
  exc_add_test(exc_daemon_closed_loop_test SOURCES closed_loop_test.cpp daemon_test.cpp calibration_sweep_test.cpp LIBS exc_rig LABELS daemon)

  # excavatord --bus sim publishes EXC_SIM_TRUTH from a helper thread (bus_backends.cpp).
  exc_add_test(exc_daemon_sim_truth_test SOURCES sim_truth_publisher_test.cpp LIBS exc_rig LABELS daemon sim)

  # KIND_TRAJECTORY signed over memq:// through the real CommandReceiver into the loop on the plant.
  exc_add_test(exc_daemon_trajectory_wire_test SOURCES trajectory_wire_test.cpp LIBS exc_rig LABELS daemon lcm)
  # Hand-over between two signed stations and restart from neutral after every interruption
  # (docs/SAFETY.md), judged by the plant's truth.
  exc_add_test(exc_daemon_handover_test SOURCES handover_wire_test.cpp neutral_restart_test.cpp LIBS exc_rig LABELS daemon lcm)
  # What EXC_STATE says about the sensors: never heard (no pose), each fault named with its numbers.
  exc_add_test(exc_daemon_sensor_report_test SOURCES sensor_report_test.cpp LIBS exc_rig LABELS daemon)
  # The loop's verdict on every task command, answered on EXC_REPLY (closed loop on the plant).
  exc_add_test(exc_daemon_command_verdict_test SOURCES command_verdict_test.cpp LIBS exc_rig LABELS daemon lcm)
  # Dig and grade through the daemon on the plant (docs/TASKS.md).
  exc_add_test(exc_daemon_task_test SOURCES task_test.cpp LIBS exc_rig LABELS daemon tasks)
  # Dig and grade planned on the worker thread, the loop's cycle time unchanged meanwhile.
  exc_add_test(exc_daemon_planning_worker_test SOURCES planning_worker_test.cpp LIBS exc_rig LABELS daemon tasks)
  # The e-fence in every mode, judged by the plant's truth at 1 ms (docs/SAFETY.md).
  exc_add_test(exc_daemon_efence_test SOURCES efence_test.cpp LIBS exc_rig LABELS daemon tasks)
  # The soft joint limits at full lever and full speed, judged by the plant's truth at 1 ms.
  exc_add_test(exc_daemon_soft_limit_test SOURCES soft_limit_test.cpp LIBS exc_rig LABELS daemon)
  # The bucket lock under Cartesian teleop and under a trajectory, judged by the plant's truth.
  exc_add_test(exc_daemon_bucket_lock_modes_test SOURCES bucket_lock_modes_test.cpp LIBS exc_rig LABELS daemon)
  # The sensor-to-command age and the sensor-group trigger (lock-step, simulated time).
  exc_add_test(exc_daemon_trigger_age_test SOURCES trigger_age_test.cpp LIBS exc_rig LABELS daemon)

  # The daemon config file on the config engine, and one error format across the three file kinds
  # (the cross-kind test reads a plant file, so it needs the simulator).
  exc_add_test(exc_daemon_config_test SOURCES daemon_config_test.cpp LIBS exc_rig LABELS daemon config)

  # The sensors' angular-rate frames end to end on the plant, judged by the truth.
  exc_add_test(exc_daemon_rate_frame_closed_loop_test SOURCES rate_frame_closed_loop_test.cpp LIBS exc_rig LABELS daemon)

  # The plant on a thread of its own behind the bus, the loop paced in real time: the hand-off, a
  # stall that is no fault, a stuck loop that still ends in PLC neutral. Serial: real time.
  exc_add_test(exc_daemon_plant_thread_test SOURCES plant_thread_bus_test.cpp paced_loop_test.cpp
               LIBS exc_rig LABELS daemon sim)
  # The same hand-off under ThreadSanitizer: the bus, the pacer, the PLC link and the test
  # instrumented (the plant, uninstrumented, runs on the plant thread alone). Not in an ASan build
  # (one sanitizer runtime per process) and only where the toolchain links -fsanitize=thread.
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS -fsanitize=thread)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=thread)
  check_cxx_source_compiles("int main() { return 0; }" EXC_HAVE_TSAN)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(EXC_HAVE_TSAN AND NOT EXC_SANITIZE)
    add_executable(exc_daemon_plant_thread_tsan_test plant_thread_bus_test.cpp
                   ${EXC_SOURCE_DIR}/src/daemon/plant_thread_bus.cpp ${EXC_SOURCE_DIR}/src/daemon/pacer.cpp
                   ${EXC_SOURCE_DIR}/src/daemon/plc_link.cpp)
    target_include_directories(exc_daemon_plant_thread_tsan_test PRIVATE ${EXC_SOURCE_DIR}/src/daemon)
    target_compile_options(exc_daemon_plant_thread_tsan_test PRIVATE -fsanitize=thread -g -O1)
    target_link_options(exc_daemon_plant_thread_tsan_test PRIVATE -fsanitize=thread)
    target_compile_definitions(exc_daemon_plant_thread_tsan_test PRIVATE EXC_SOURCE_DIR="${EXC_SOURCE_DIR}")
    target_link_libraries(exc_daemon_plant_thread_tsan_test PRIVATE exc_sim exc_lcm exc_can exc_core
                          GTest::gtest GTest::gtest_main Threads::Threads)
    add_test(NAME daemon.plant_thread_tsan COMMAND exc_daemon_plant_thread_tsan_test)
    # halt_on_error: a race is a failure, not a warning in the log.
    set_tests_properties(daemon.plant_thread_tsan PROPERTIES LABELS "daemon;sim;tsan" RUN_SERIAL TRUE TIMEOUT 120
                         ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1 second_deadlock_stack=1")
  endif()

  # Its own binary: it interposes malloc for the whole process.
  exc_add_test(exc_daemon_alloc_test SOURCES alloc_test.cpp LIBS exc_rig LABELS daemon)

  # exc-sim and excavatord as two processes over cannelloni UDP, teleop over udpm in a private
  # network namespace. Serial: it runs in real time and the loop's overrun rule is strict.
  # excavatord --log, exc-log to CSV and plots, and the CAN log replayed (udpm in a namespace).
  add_test(NAME daemon.session_log_e2e
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/session_log_e2e_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR})
  set_tests_properties(daemon.session_log_e2e PROPERTIES
    LABELS "daemon;netns;log" SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 180)

  add_test(NAME daemon.multiprocess_cannelloni_udpm
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multiprocess_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR})
  set_tests_properties(daemon.multiprocess_cannelloni_udpm PROPERTIES
    LABELS "daemon;netns" SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 60)

  # sd_notify: READY=1 and WATCHDOG=1 to a fake NOTIFY_SOCKET, and no pings while the loop stalls.
  add_test(NAME daemon.systemd_notify
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/notify_test.py ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR})
  set_tests_properties(daemon.systemd_notify PROPERTIES LABELS "daemon;service" RUN_SERIAL TRUE TIMEOUT 60)
endif()
