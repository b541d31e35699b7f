# The command lines of the programs (label "cli"): exc_cli's conventions in-process, and exc-sim,
# exc-teleop and exc-bench run as programs. excavatord's and exc-kinematics' live with their
# rooms (test/daemon/options_test.cpp, test/core/exc_kinematics_cli_test.cpp).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

exc_add_test(exc_cli_test SOURCES exc_cli_test.cpp LIBS exc_cli LABELS cli)

set(_progs teleop)
if(EXC_WITH_SIM)  # exc-sim and exc-bench exist only with the simulator
  list(APPEND _progs sim bench)
endif()
foreach(_prog ${_progs})
  exc_add_test(exc_${_prog}_cli_test SOURCES exc_${_prog}_cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS cli)
  target_compile_definitions(exc_${_prog}_cli_test PRIVATE EXC_PROJECT_VERSION="${PROJECT_VERSION}")
endforeach()
target_compile_definitions(exc_teleop_cli_test PRIVATE EXC_TELEOP_EXE="$<TARGET_FILE:exc-teleop>")
add_dependencies(exc_teleop_cli_test exc-teleop)
if(EXC_WITH_SIM)
  target_compile_definitions(exc_sim_cli_test PRIVATE EXC_SIM_EXE="$<TARGET_FILE:exc-sim>")
  target_compile_definitions(exc_bench_cli_test PRIVATE EXC_BENCH_EXE="$<TARGET_FILE:exc-bench>")
  add_dependencies(exc_sim_cli_test exc-sim)
  add_dependencies(exc_bench_cli_test exc-bench)
endif()

# excavatord's outside inputs (docs/RELIABILITY.md), run as the program.
exc_add_test(excavatord_input_test SOURCES excavatord_input_test.cpp LABELS cli)
target_compile_definitions(excavatord_input_test PRIVATE EXCAVATORD_EXE="$<TARGET_FILE:excavatord>")
add_dependencies(excavatord_input_test excavatord)

# The calibration programs' numbers (docs/RELIABILITY.md), run as programs.
exc_add_test(calib_cli_input_test SOURCES calib_cli_input_test.cpp LABELS cli calib)
target_compile_definitions(calib_cli_input_test PRIVATE EXC_CALIBRATE_ARM_EXE="$<TARGET_FILE:exc-calibrate-arm>"
                           EXC_FIT_JOINTS_EXE="$<TARGET_FILE:exc-fit-joints>")
add_dependencies(calib_cli_input_test exc-calibrate-arm exc-fit-joints)
if(EXC_WITH_SIM)  # exc-calib-sim-data (test/calib) needs the simulator
  target_compile_definitions(calib_cli_input_test PRIVATE EXC_CALIB_SIM_DATA_EXE="$<TARGET_FILE:exc-calib-sim-data>")
  add_dependencies(calib_cli_input_test exc-calib-sim-data)
endif()

# --lcm URLs are checked before liblcm sees them, in every program that takes one.
exc_add_test(lcm_url_cli_test SOURCES lcm_url_cli_test.cpp LABELS cli)
target_compile_definitions(lcm_url_cli_test PRIVATE EXCAVATORD_EXE="$<TARGET_FILE:excavatord>"
                           EXC_TELEOP_EXE="$<TARGET_FILE:exc-teleop>"
                           EXC_CALIBRATE_ARM_EXE="$<TARGET_FILE:exc-calibrate-arm>"
                           EXC_FIT_JOINTS_EXE="$<TARGET_FILE:exc-fit-joints>")
add_dependencies(lcm_url_cli_test excavatord exc-teleop exc-calibrate-arm exc-fit-joints)
if(EXC_WITH_SIM)
  target_compile_definitions(lcm_url_cli_test PRIVATE EXC_SIM_EXE="$<TARGET_FILE:exc-sim>")
  add_dependencies(lcm_url_cli_test exc-sim)
endif()
