# exc-teleop, the operator station (label "teleop"): its units in-process; the program under tmux,
# fed joystick events through a FIFO, and end to end with excavatord and the simulated plant.
exc_add_test(teleop_units_test SOURCES teleop_units_test.cpp LIBS exc_teleop_input LABELS teleop)
# Scripts and trajectories read as every outside input, the one number grammar, one function per
# button and axis in the map.
exc_add_test(teleop_files_test SOURCES teleop_files_test.cpp LIBS exc_teleop_input LABELS teleop)

# A stand-in for the daemon's LCM side that records what the station sends (the process tests).
add_executable(teleop_recorder teleop_recorder.cpp)
target_link_libraries(teleop_recorder PRIVATE exc_lcm exc_options)

find_program(TMUX_EXE tmux)
if(TMUX_EXE)
  add_test(NAME teleop.keyboard_tmux
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/keyboard_tmux_test.sh $<TARGET_FILE:exc-teleop>
                   $<TARGET_FILE:teleop_recorder> ${TMUX_EXE})
  set_tests_properties(teleop.keyboard_tmux PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE
                       LABELS "teleop;netns")
endif()
add_test(NAME teleop.joystick_fifo
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/joystick_fifo_test.sh $<TARGET_FILE:exc-teleop>
                 $<TARGET_FILE:teleop_recorder>)
set_tests_properties(teleop.joystick_fifo PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 90 RUN_SERIAL TRUE
                     LABELS "teleop;netns")
if(EXC_WITH_SIM)
  add_test(NAME teleop.cartesian_rectangle_e2e
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cartesian_rectangle_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR}
                   $<TARGET_FILE:teleop_recorder>)
  set_tests_properties(teleop.cartesian_rectangle_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE
                       LABELS "teleop;netns")
  # `exc-teleop task trajectory FILE` against excavatord and exc-sim: SUCCEEDED, REJECTED, FAILED.
  add_test(NAME teleop.trajectory_oneshot_e2e
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/trajectory_oneshot_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR}
                   $<TARGET_FILE:teleop_recorder>)
  set_tests_properties(teleop.trajectory_oneshot_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE
                       LABELS "teleop;netns")
endif()

# Every command gets an answer (EXC_REPLY); forged EXC_STATE neither locks out nor swallows a stop:
# excavatord on its embedded simulator, per-station keys, stations and a forger over udpm.
add_executable(state_forger state_forger.cpp)
target_link_libraries(state_forger PRIVATE exc_lcm exc_options)
if(EXC_WITH_SIM)
  add_test(NAME teleop.answers_e2e
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/answers_netns_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR}
                   $<TARGET_FILE:state_forger>)
  set_tests_properties(teleop.answers_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE
                       LABELS "teleop;netns")
endif()

# The Java jar for lcm-spy (built by src/lcm where javac and liblcm-java are found).
if(TARGET exc_lcm_types_jar AND Java_JAVA_EXECUTABLE)
  add_executable(lcm_types_dump lcm_types_dump.cpp)
  target_link_libraries(lcm_types_dump PRIVATE exc_lcm)
  add_test(NAME teleop.lcm_java_jar
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/lcm_java_jar_test.sh ${Java_JAVAC_EXECUTABLE} ${Java_JAVA_EXECUTABLE}
                   ${LCM_JAR} $<TARGET_PROPERTY:exc_lcm_types_jar,JAR_FILE> $<TARGET_FILE:lcm_types_dump>
                   ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(teleop.lcm_java_jar PROPERTIES LABELS teleop TIMEOUT 120)
endif()
