# calib/: the paper's Section III as two CLI tools over one library (exc_calib).
#   exc-calibrate-arm  Eq. (7)-(8) with Ceres: arm lengths, sensor mounting angles, bucket tip
#   exc-fit-joints     the two-stage least squares of Eq. (9)-(10): the joint models
# Data formats and procedures: calib/README.md. The only room that needs Ceres.
find_package(Ceres REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(exc_calib STATIC
  src/data_file.cpp
  src/arm_data.cpp
  src/arm_calibration.cpp
  src/joint_data.cpp
  src/joint_fit.cpp
  src/report.cpp
  src/output_files.cpp
  src/gain_design.cpp
  src/valve_timing.cpp
)
target_include_directories(exc_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# exc_lcm: the decoded arm state (exc::lcm::ArmStateSnapshot) the machine link hands out, and the
# generated exc.arm_state_t the log reader decodes.
target_link_libraries(exc_calib PUBLIC exc_core exc_lcm Ceres::ceres nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::SODIUM exc_options)
target_compile_definitions(exc_calib PRIVATE
  EXC_CALIB_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_calibration.py"
  EXC_CALIB_INSTALLED_PLOT_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/plot_calibration.py")

# The collect procedures and the machine link (exc/calib/machine_link.hpp, collect.hpp): what the
# tools see of the running daemon. Over LCM it signs as exc-teleop does (exc/lcm/daemon_session.hpp).
add_library(exc_calib_collect STATIC
  src/machine_link.cpp
  src/lcm_link.cpp
  src/arm_collect.cpp
  src/sweep_collect.cpp
  src/timing_collect.cpp
)
target_include_directories(exc_calib_collect PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(exc_calib_collect PUBLIC exc_calib exc_lcm PRIVATE exc_options)

add_executable(exc-calibrate-arm exc_calibrate_arm_main.cpp)
target_link_libraries(exc-calibrate-arm PRIVATE exc_calib exc_calib_collect exc_lcm CLI11::CLI11 exc_cli exc_options)
add_executable(exc-fit-joints exc_fit_joints_main.cpp)
target_link_libraries(exc-fit-joints PRIVATE exc_calib exc_calib_collect exc_lcm CLI11::CLI11 exc_cli exc_options)

install(TARGETS exc-calibrate-arm exc-fit-joints RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS plot_calibration.py DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord)
