# Tests of exc_lcm and exc-teleop's input mapping. Label "lcm".
exc_add_test(lcm_transport_test SOURCES transport_test.cpp LIBS exc_lcm LABELS lcm)
# tcpq:// without a server: liblcm aborted in FD_SET(-1); its own binary.
exc_add_test(lcm_transport_fd_test SOURCES transport_fd_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(lcm_auth_test SOURCES auth_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(lcm_command_gate_test SOURCES command_gate_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(lcm_realtime_buffer_test SOURCES realtime_buffer_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(lcm_command_receiver_test SOURCES command_receiver_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(lcm_wire_check_test SOURCES wire_check_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(lcm_state_publisher_test SOURCES state_publisher_test.cpp LIBS exc_lcm LABELS lcm)
# Interposes malloc to prove the loop-side handoff calls allocate nothing: its own binary.
exc_add_test(lcm_handoff_alloc_test SOURCES handoff_alloc_test.cpp LIBS exc_lcm LABELS lcm)
exc_add_test(teleop_input_test SOURCES teleop_input_test.cpp LIBS exc_teleop_input LABELS lcm)
exc_add_test(teleop_session_test SOURCES teleop_session_test.cpp LIBS exc_lcm LABELS lcm)
# Answers on EXC_REPLY, the loss count, and forged EXC_STATE: exc-teleop's CommandStream against
# the real CommandReceiver in process.
exc_add_test(lcm_command_answer_test SOURCES command_answer_test.cpp LIBS exc_teleop_input LABELS lcm)

# udpm:// between processes inside a private network namespace, plus lcm-logger / lcm-logplayer.
add_executable(lcm_probe lcm_probe.cpp)
target_link_libraries(lcm_probe PRIVATE exc_lcm exc_options)
find_program(LCM_LOGGER lcm-logger)
find_program(LCM_LOGPLAYER lcm-logplayer)
if(LCM_LOGGER AND LCM_LOGPLAYER)
  add_test(NAME lcm_udpm_netns_test
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/udpm_netns_test.sh $<TARGET_FILE:exc-teleop> $<TARGET_FILE:lcm_probe>)
  set_tests_properties(lcm_udpm_netns_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS "lcm;netns"
                       RUN_SERIAL TRUE)
endif()

# KIND_PAUSE / KIND_RESUME signed over memq:// through the real CommandReceiver into the daemon's
# loop on the simulated plant (needs the simulator).
if(EXC_WITH_SIM)
  exc_add_test(lcm_pause_resume_wire_test SOURCES pause_resume_wire_test.cpp LIBS exc_rig
               LABELS lcm daemon)
endif()
