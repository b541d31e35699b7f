# exc-kinematics: forward / inverse kinematics of a machine file for a person at a terminal.
# The command line is a small library so that tests can run it in-process as well as as a program.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(exc_kinematics_cli STATIC
  kinematics_cli.cpp
)
target_include_directories(exc_kinematics_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exc_kinematics_cli PUBLIC exc_core PRIVATE exc_cli nlohmann_json::nlohmann_json exc_options)

add_executable(exc-kinematics
  exc_kinematics_main.cpp
)
target_link_libraries(exc-kinematics PRIVATE exc_kinematics_cli exc_cli exc_options)
install(TARGETS exc-kinematics RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
