# calib/ (exc_calib, exc-calibrate-arm, exc-fit-joints). Label `calib`.
# exc_core must not depend on Ceres, so the ceres::Jet test of the templated kinematics lives here.
find_package(CLI11 CONFIG REQUIRED)
exc_add_test(exc_calib_test
  SOURCES
    arm_kinematics_test.cpp
    arm_calibration_test.cpp
    joint_fit_test.cpp
    data_file_test.cpp
    gain_design_test.cpp
  LIBS exc_calib
  LABELS calib)

# The valve-timing fit on synthetic responses with known timing (exc-fit-joints fit-timing).
exc_add_test(exc_calib_valve_timing_test SOURCES valve_timing_test.cpp LIBS exc_calib LABELS calib)

# EXC_STATE samples -> rows and the lcm-logger reader (logs written with liblcm's LogFile).
exc_add_test(exc_calib_log_test SOURCES sweep_log_test.cpp LIBS exc_calib exc_lcm LABELS calib)

# Inputs read as every outside input (FIFO, /dev/zero, byte-order mark) and the one number grammar.
exc_add_test(exc_calib_input_test SOURCES input_files_test.cpp LIBS exc_calib_collect LABELS calib)

# Stillness on the inclinometers' own angles (collect's wait before it averages): a scripted link.
exc_add_test(exc_calib_stillness_test SOURCES stillness_test.cpp LIBS exc_calib_collect LABELS calib)

if(EXC_WITH_SIM)  # the simulated-plant procedure and the figures tool need MuJoCo
  add_library(exc_calib_sim_collect STATIC sim_collect.cpp)
  target_include_directories(exc_calib_sim_collect PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(exc_calib_sim_collect PUBLIC exc_calib exc_sim exc_can exc_rig PRIVATE exc_options)

  # Against the simulated plant in lock-step (MuJoCo): a few simulated minutes each.
  exc_add_test(exc_calib_sim_test
    SOURCES sim_calibration_test.cpp
    LIBS exc_calib_sim_collect
    LABELS calib sim)

  # The collect procedures through the in-process lock-step daemon (exc-bench's rig and link).
  exc_add_test(exc_calib_collect_test
    SOURCES collect_test.cpp
    LIBS exc_rig exc_calib_collect
    LABELS calib sim)
  # collect-timing through the same rig: stop, resume, fit against the plant's truth, a refusal.
  exc_add_test(exc_calib_timing_collect_test
    SOURCES timing_collect_test.cpp
    LIBS exc_rig exc_calib_collect
    LABELS calib sim)

  # Accelerometer-only inclinometers: commissioning end to end and the sensor faults' bounds.
  exc_add_test(exc_calib_accelerometer_sensors_test
    SOURCES accelerometer_sensors_test.cpp
    LIBS exc_rig exc_calib_collect
    LABELS calib sim safety)

  # The LCM link against the daemon's own LCM side and loop, in-process over memq:// (real time).
  exc_add_test(exc_calib_lcm_link_test
    SOURCES lcm_link_test.cpp
    LIBS exc_rig exc_calib_collect exc_daemon
    LABELS calib sim lcm)

  # The calibration's accuracy figures on a simulated plant: writes the data files the CLIs read, and
  # evaluates a calibrated machine file against the plant's truth (not a test, a bench tool).
  # The daemon's own sweep tasks on the simulated plant, fitted (collect's path, one joint).
  exc_add_test(exc_calib_daemon_sweep_test
    SOURCES daemon_sweep_fit_test.cpp
    LIBS exc_calib exc_rig
    LABELS calib sim daemon)
  target_include_directories(exc_calib_daemon_sweep_test PRIVATE ${EXC_SOURCE_DIR}/test/daemon)

  # A real lcm-logger file of the daemon's sweep tasks, recorded over udpm in `unshare -n`.
  add_executable(exc_sweep_state_pub sweep_state_pub.cpp)
  target_include_directories(exc_sweep_state_pub PRIVATE ${EXC_SOURCE_DIR}/test/daemon)
  target_compile_definitions(exc_sweep_state_pub PRIVATE EXC_SOURCE_DIR="${EXC_SOURCE_DIR}")
  target_link_libraries(exc_sweep_state_pub PRIVATE exc_calib exc_rig exc_lcm exc_options)
  add_test(NAME calib.sweep_log_udpm
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sweep_log_udpm_test.sh $<TARGET_FILE:exc_sweep_state_pub>
                   $<TARGET_FILE:exc-fit-joints> ${EXC_SOURCE_DIR}/config/machines/ze205e.yaml)
  set_tests_properties(calib.sweep_log_udpm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "calib;netns")

  # docs/CALIBRATION.md's walk-through, its commands extracted from the doc and run as written
  # (excavatord --bus sim and the tools over udpm in a network namespace), judged by the truth.
  add_test(NAME calib.walkthrough
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/walkthrough_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR})
  set_tests_properties(calib.walkthrough PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS "walkthrough;netns")

  add_executable(exc-calib-sim-data sim_data_main.cpp)
  target_link_libraries(exc-calib-sim-data PRIVATE exc_calib_sim_collect CLI11::CLI11 exc_cli exc_options)
endif()

# The two CLIs end to end on temporary copies of a machine file.
exc_add_test(exc_calib_cli_test
  SOURCES cli_test.cpp
  LIBS exc_calib exc_calib_collect
  LABELS calib tools)
target_compile_definitions(exc_calib_cli_test PRIVATE
  EXC_CALIBRATE_ARM_EXE="$<TARGET_FILE:exc-calibrate-arm>"
  EXC_FIT_JOINTS_EXE="$<TARGET_FILE:exc-fit-joints>")
add_dependencies(exc_calib_cli_test exc-calibrate-arm exc-fit-joints)

# The plots people read (exc-bench's plot_results.py, plot_calibration.py) on inputs of known
# content: every promised PNG, the grade profile judged in centimetres.
add_test(NAME plots.people_read COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/plots_test.py ${EXC_SOURCE_DIR})
set_tests_properties(plots.people_read PROPERTIES LABELS "calib;bench;plots" SKIP_RETURN_CODE 77 TIMEOUT 120)
# calib depends on the LCM room, not on exc-teleop (the session a station signs with is the LCM
# room's): no calib file includes a src/teleop header, calib/CMakeLists.txt links none of its
# libraries.
add_test(NAME calib.no_teleop_dependency
         COMMAND ${CMAKE_COMMAND} -DCALIB_DIR=${EXC_SOURCE_DIR}/calib -DTELEOP_DIR=${EXC_SOURCE_DIR}/src/teleop
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/no_teleop_dependency.cmake)
set_tests_properties(calib.no_teleop_dependency PROPERTIES LABELS calib TIMEOUT 60)
