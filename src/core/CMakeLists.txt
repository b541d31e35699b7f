# exc_core: arm model (Eq. 1-4, IK), joint model (Eq. 5, 9, 10), machine configuration, filters,
# PID, estimator. Uses Eigen and yaml-cpp only.

# exc_core_io: opening outside input files (file_input.hpp), the one atomic save of output files
# (file_output.hpp), the one number grammar (decimal.hpp), running a helper program without a
# shell (run_program.hpp) and a thread's real-time set-up (realtime.hpp: excavatord and exc-sim).
# No dependencies, so that exc_can (replay logs) uses it as well.
add_library(exc_core_io STATIC
  decimal.cpp
  file_input.cpp
  file_output.cpp
  realtime.cpp
  run_program.cpp
)
target_include_directories(exc_core_io PUBLIC ${EXC_INCLUDE_DIR})
target_link_libraries(exc_core_io PRIVATE exc_options)

add_library(exc_core STATIC
  arm_model.cpp
  joint_model.cpp
  pid.cpp
  filters.cpp
  estimator.cpp
  config_schema.cpp
  joint_kalman.cpp
  machine_config.cpp
)
target_include_directories(exc_core PUBLIC ${EXC_INCLUDE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(exc_core PUBLIC Eigen3::Eigen yaml-cpp exc_core_io PRIVATE exc_options)
