# exc_lcm: LCM message types (generated from types/*.lcm at build time), the Transport interface
# with liblcm and in-memory implementations, message authentication (libsodium) and the
# real-time-safe handoff threads between the 100 Hz loop and LCM.

set(EXC_LCM_TYPES arm_state_t teleop_cmd_t task_cmd_t task_status_t sim_truth_t command_reply_t
                  guidance_t)
set(EXC_LCM_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)

set(_lcm_sources "")
set(_lcm_headers "")
foreach(t IN LISTS EXC_LCM_TYPES)
  list(APPEND _lcm_sources ${CMAKE_CURRENT_SOURCE_DIR}/types/${t}.lcm)
  list(APPEND _lcm_headers ${EXC_LCM_GEN_DIR}/cpp/exc/${t}.hpp)
endforeach()

add_custom_command(
  OUTPUT ${_lcm_headers}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${EXC_LCM_GEN_DIR}/cpp ${_lcm_sources}
  DEPENDS ${_lcm_sources}
  COMMENT "lcm-gen --cpp: exc LCM types"
  VERBATIM)
add_custom_target(exc_lcm_types_cpp DEPENDS ${_lcm_headers})

add_library(exc_lcm STATIC
  auth.cpp
  command_gate.cpp
  command_receiver.cpp
  daemon_session.cpp
  messages.cpp
  wire_check.cpp
  state_publisher.cpp
  transport.cpp
)
add_dependencies(exc_lcm exc_lcm_types_cpp)
target_include_directories(exc_lcm PUBLIC ${EXC_INCLUDE_DIR})
# SYSTEM: lcm-gen's code uses C casts and narrowing that -Wold-style-cast/-Wconversion reject.
target_include_directories(exc_lcm SYSTEM PUBLIC ${EXC_LCM_GEN_DIR}/cpp)
target_link_libraries(exc_lcm PUBLIC PkgConfig::LCM PkgConfig::SODIUM Threads::Threads PRIVATE exc_core_io exc_options)
# liblcm's inline codecs (lcm_coretypes.h) read doubles through int64_t pointers: under GCC's
# strict-aliasing optimisation a message filled and encoded in one function can be encoded before
# its doubles are stored (a round trip decoded zeros). Every user of the generated types gets the
# flag, so no call site has to be written around it.
target_compile_options(exc_lcm PUBLIC -fno-strict-aliasing)

# Java classes and a jar, so lcm-spy can decode our channels (optional: only where javac, jar and
# liblcm-java's lcm.jar are found); the one rule for it, installed, tested by teleop.lcm_java_jar:
#   CLASSPATH=/usr/share/java/lcm.jar:<build>/src/lcm/exc_lcm_types.jar lcm-spy
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
  include(UseJava)
  set(_java_sources "")
  foreach(t IN LISTS EXC_LCM_TYPES)
    list(APPEND _java_sources ${EXC_LCM_GEN_DIR}/java/exc/${t}.java)
  endforeach()
  add_custom_command(
    OUTPUT ${_java_sources}
    COMMAND ${LCM_GEN} --java --jpath ${EXC_LCM_GEN_DIR}/java ${_lcm_sources}
    DEPENDS ${_lcm_sources}
    COMMENT "lcm-gen --java: exc LCM types"
    VERBATIM)
  add_jar(exc_lcm_types_jar SOURCES ${_java_sources} INCLUDE_JARS ${LCM_JAR} OUTPUT_NAME exc_lcm_types)
  install_jar(exc_lcm_types_jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
  message(STATUS "exc LCM types: Java jar for lcm-spy (${LCM_JAR})")
else()
  message(STATUS "exc LCM types: no Java jar (needs javac, jar and liblcm-java's lcm.jar)")
endif()
