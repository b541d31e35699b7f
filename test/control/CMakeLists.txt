exc_add_test(exc_control_test
  SOURCES
    modes_test.cpp
    supervisor_test.cpp
    limits_test.cpp
    joint_teleop_test.cpp
    joint_velocity_controller_test.cpp
    joint_trajectory_controller_test.cpp
    cartesian_teleop_test.cpp
    mode_manager_test.cpp
    calibration_sweep_test.cpp
    goal_test.cpp
    settings_from_test.cpp
  LIBS exc_control
  LABELS control)

# Its own binary: it interposes malloc for the whole process.
exc_add_test(exc_control_alloc_test SOURCES controller_alloc_test.cpp LIBS exc_control LABELS control)

# Hand-run compute figures (not a test): build/test/control/exc_controller_timing [cycles]
add_executable(exc_controller_timing controller_timing.cpp)
target_link_libraries(exc_controller_timing PRIVATE exc_control exc_options)
