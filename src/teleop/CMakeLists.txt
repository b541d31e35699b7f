# exc-teleop: the operator's station (keyboard, gamepad, script; task commands; live status view).
# Everything but main() lives in a library so test/teleop and test/lcm test it without a terminal.
add_library(exc_teleop_input STATIC
  teleop_input.cpp     # script, one-shot task arguments, trajectory CSV
  teleop_map.cpp       # the input map file, dead band / expo, ISO / SAE
  input_devices.cpp    # raw terminal, key repeat, js_event / input_event
  station.cpp          # keys, buttons and the command line -> sample and task commands
  command_stream.cpp   # stamped, signed, published commands; the stop
  status_model.cpp     # EXC_STATE / EXC_TASK_STATUS / EXC_SIM_TRUTH for the view
  screen.cpp)          # the 80x24 view and its flicker-free redraw
target_include_directories(exc_teleop_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exc_teleop_input PUBLIC exc_lcm exc_core PRIVATE exc_options)

find_package(CLI11 CONFIG REQUIRED)  # the command line, through exc_cli (src/cli)
add_executable(exc-teleop teleop_main.cpp)
target_link_libraries(exc-teleop PRIVATE exc_teleop_input exc_lcm exc_cli exc_options)
install(TARGETS exc-teleop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
