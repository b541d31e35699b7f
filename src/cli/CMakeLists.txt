# exc_cli: the command-line conventions shared by every exc program (on CLI11): --version, the
# exit codes, how a bad argument is reported. Its own room because every program links it, the
# daemon's and the tools' alike; src/tools holds one program (exc-kinematics).
find_package(CLI11 CONFIG REQUIRED)

add_library(exc_cli STATIC
  exc_cli.cpp
)
target_include_directories(exc_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(exc_cli PRIVATE ${CMAKE_BINARY_DIR}/generated)  # exc/core/version.hpp
target_link_libraries(exc_cli PUBLIC CLI11::CLI11 PRIVATE exc_core_io exc_options)
