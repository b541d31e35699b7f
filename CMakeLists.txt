# excavatord — human-in-the-loop automation for the arm of a hydraulic excavator.
# One CMake target per room of docs/ARCHITECTURE.md; every dependency is a Debian 12 package.
cmake_minimum_required(VERSION 3.25)
project(excavatord VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Human-in-the-loop automation for hydraulic excavator arms")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(BUILD_TESTING "Build the unit, closed-loop and fuzz tests" ON)
option(STRICT "Treat compiler warnings as errors" OFF)
option(EXC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EXC_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# The simulated excavator (exc_sim, exc-sim, exc-bench, the closed-loop tests) needs MuJoCo and,
# through it, the GL stack. The cab PC build (-DEXC_WITH_SIM=OFF) has neither: excavatord and the
# .deb then depend on no libmujoco / libGL, and `--bus sim` says that the build has no simulator.
option(EXC_WITH_SIM "Build the MuJoCo simulator, exc-bench and the closed-loop tests" ON)

include(GNUInstallDirs)

# ---- dependencies (all Debian 12 packages; see .ci/apt-packages.txt) --------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
# Ceres and NLopt are found by the rooms that use them, not here: calib/CMakeLists.txt calls
# find_package(Ceres) (calibration), a future src/planning room will call find_package(NLopt).
if(EXC_WITH_SIM)
  find_package(mujoco REQUIRED)
endif()
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_program(LCM_GEN lcm-gen REQUIRED)
find_package(Java COMPONENTS Runtime Development QUIET)  # the LCM types' jar (src/lcm) and its test
find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java NO_DEFAULT_PATH)

# ---- warnings and sanitizers, applied per target through exc_options ---------------------------
add_library(exc_options INTERFACE)
target_compile_options(exc_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast)
if(STRICT)
  target_compile_options(exc_options INTERFACE -Werror)
endif()
if(EXC_SANITIZE)
  target_compile_options(exc_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(exc_options INTERFACE -fsanitize=address,undefined)
endif()

set(EXC_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)
set(EXC_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
configure_file(include/exc/core/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/exc/core/version.hpp @ONLY)

# ---- the rooms, in dependency order ------------------------------------------------------------
add_subdirectory(src/core)      # exc_core: arm model, joint model, machine config, filters, PID
add_subdirectory(src/can)       # exc_can: frames, buses, J1939 codecs, logs
add_subdirectory(src/control)   # exc_control: supervisor, controllers (knows neither CAN nor LCM)
add_subdirectory(src/planning)  # exc_planning: Cartesian paths, time scaling, dig and grade planners
add_subdirectory(src/lcm)       # exc_lcm: generated types, transport interface, authentication
add_subdirectory(src/cli)       # exc_cli: the command-line conventions every program shares
if(EXC_WITH_SIM)
  add_subdirectory(sim)         # exc_sim: MuJoCo hydraulic plant speaking CAN
endif()
add_subdirectory(src/tools)     # exc-kinematics
add_subdirectory(src/daemon)    # excavatord
add_subdirectory(src/teleop)    # exc-teleop
add_subdirectory(src/view)      # exc-view: the guidance page
add_subdirectory(calib)         # exc_calib, exc-calibrate-arm, exc-fit-joints (Ceres)
if(EXC_WITH_SIM)
  add_subdirectory(src/rig)     # exc_rig: the daemon in lock-step with the simulated plant
  add_subdirectory(src/bench)   # exc-bench: the product's figures, measured in simulation
endif()

if(BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # exc_add_test(NAME SOURCES a.cpp b.cpp LIBS lib... [LABELS l...])
  function(exc_add_test name)
    cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main exc_options)
    target_compile_definitions(${name} PRIVATE EXC_SOURCE_DIR="${EXC_SOURCE_DIR}"
                               EXC_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
  endfunction()
  add_subdirectory(test)
endif()

if(EXC_FUZZ)
  add_subdirectory(test/fuzz)
endif()

# ---- installation and the .deb ------------------------------------------------------------------
install(FILES config/systemd/excavatord.service DESTINATION lib/systemd/system)
install(FILES config/systemd/excavatord.sysusers DESTINATION lib/sysusers.d RENAME excavatord.conf)
# /etc for a system install (prefix /usr, as the .deb is built), <prefix>/etc otherwise, so that
# `cmake --install --prefix DIR` stays inside DIR. The daemon looks in the same place.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(EXC_CONFIG_DESTINATION /etc/excavatord)
else()
  set(EXC_CONFIG_DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/excavatord)
endif()
install(FILES config/excavatord.yaml DESTINATION ${EXC_CONFIG_DESTINATION})
install(DIRECTORY config/machines/ DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord/machines FILES_MATCHING PATTERN "*.yaml")
install(FILES config/excavator.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME excavatord)
set(CPACK_PACKAGE_CONTACT "excavatord maintainers <maintainers@excavatord.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_SOURCE_DIR}/config/debian/postinst
                                       ${CMAKE_CURRENT_SOURCE_DIR}/config/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
