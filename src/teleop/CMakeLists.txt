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

find_package(CLI11 CONFIG REQUIRED)  # the command line, through exc_cli (src/tools)
add_executable(exc-teleop teleop_main.cpp)
target_link_libraries(exc-teleop PRIVATE exc_teleop_input exc_lcm exc_cli exc_options)
install(TARGETS exc-teleop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The LCM types as a Java jar, so lcm-spy can decode every channel (optional: only where javac and
# liblcm-java's lcm.jar are found). lcm-spy -c build/src/teleop/exc_lcm_types.jar (docs/TELEOP.md).
find_package(Java COMPONENTS Runtime Development QUIET)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java NO_DEFAULT_PATH)
find_program(LCM_GEN_EXE lcm-gen)
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR AND LCM_GEN_EXE)
  file(GLOB _exc_lcm_types CONFIGURE_DEPENDS ${EXC_SOURCE_DIR}/src/lcm/types/*.lcm)
  set(_java_dir ${CMAKE_CURRENT_BINARY_DIR}/lcm_java)
  set(_jar ${CMAKE_CURRENT_BINARY_DIR}/exc_lcm_types.jar)
  add_custom_command(
    OUTPUT ${_jar}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${_java_dir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_java_dir}/src ${_java_dir}/classes
    COMMAND ${LCM_GEN_EXE} --java --jpath ${_java_dir}/src ${_exc_lcm_types}
    COMMAND ${CMAKE_COMMAND} -DJAVAC=${Java_JAVAC_EXECUTABLE} -DLCM_JAR=${LCM_JAR} -DSRC=${_java_dir}/src
            -DOUT=${_java_dir}/classes -P ${CMAKE_CURRENT_SOURCE_DIR}/javac_all.cmake
    COMMAND ${Java_JAR_EXECUTABLE} cf ${_jar} -C ${_java_dir}/classes .
    DEPENDS ${_exc_lcm_types} ${CMAKE_CURRENT_SOURCE_DIR}/javac_all.cmake
    COMMENT "lcm-gen --java: ${_jar} for lcm-spy"
    VERBATIM)
  add_custom_target(exc_lcm_java ALL DEPENDS ${_jar})
  message(STATUS "exc LCM types: Java jar for lcm-spy (${LCM_JAR})")
else()
  message(STATUS "exc LCM types: no Java jar (needs javac, jar, lcm-gen and liblcm-java's lcm.jar)")
endif()
