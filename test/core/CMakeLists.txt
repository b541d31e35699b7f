exc_add_test(exc_core_test
  SOURCES
    arm_model_test.cpp
    joint_model_test.cpp
    pid_test.cpp
    filters_test.cpp
    estimator_test.cpp
    joint_kalman_test.cpp
    machine_config_test.cpp
    machine_limits_keys_test.cpp
  LIBS exc_core
  LABELS core)

# Opening outside input files and running helper programs without a shell (exc_core_io).
exc_add_test(file_input_test SOURCES file_input_test.cpp LIBS exc_core_io LABELS core)
# The one atomic save of output files and the output-over-input check (exc_core_io).
exc_add_test(file_output_test SOURCES file_output_test.cpp LIBS exc_core_io LABELS core)
# The one number grammar, in every reader (exc_core: the config files use it too).
exc_add_test(decimal_test SOURCES decimal_test.cpp LIBS exc_core LABELS core)

# exc-kinematics (src/tools): in-process CLI tests and runs of the real program.
exc_add_test(exc_kinematics_cli_test
  SOURCES
    exc_kinematics_cli_test.cpp
  LIBS exc_kinematics_cli
  LABELS core tools)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(exc_kinematics_cli_test PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(exc_kinematics_cli_test PRIVATE EXC_KINEMATICS_EXE="$<TARGET_FILE:exc-kinematics>"
                           EXC_PROJECT_VERSION="${PROJECT_VERSION}")
add_dependencies(exc_kinematics_cli_test exc-kinematics)
