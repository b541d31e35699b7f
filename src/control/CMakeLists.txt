# exc_control: safety supervisor, limits and controllers. Knows neither CAN nor LCM: it takes an
# estimated state and plain input structs and returns modes and duties. Uses exc_core only.
add_library(exc_control STATIC
  modes.cpp
  supervisor.cpp
  limits.cpp
  joint_teleop.cpp
  joint_velocity_controller.cpp
  joint_trajectory_controller.cpp
  cartesian_teleop.cpp
  joint_space_controllers.cpp
  mode_manager.cpp
  calibration_sweep.cpp
  dig_grade_controller.cpp
  goal.cpp
)
target_link_libraries(exc_control PUBLIC exc_core PRIVATE exc_options)
