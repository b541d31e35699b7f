# Tests of exc_can: codecs, buses (socketcan over a socketpair, cannelloni on 127.0.0.1), candump
# logs, and cross-checks against python3-can and python3-canmatrix with config/excavator.dbc.
exc_add_test(exc_can_test
  SOURCES
    bus_input_test.cpp
    bus_registry_test.cpp
    can_bus_test.cpp
    candump_test.cpp
    cannelloni_test.cpp
    j1939_test.cpp
    socketcan_bus_test.cpp
  LIBS exc_can
  LABELS can)

# Cross-checks against third-party tools (Debian python3-can, python3-canmatrix). The system
# interpreter is preferred: that is where the Debian packages are installed.
add_executable(exc_can_golden can_golden.cpp)
set_target_properties(exc_can_golden PROPERTIES OUTPUT_NAME exc-can-golden)
target_link_libraries(exc_can_golden PRIVATE exc_can exc_options)

find_program(EXC_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT EXC_SYSTEM_PYTHON3)
  find_program(EXC_SYSTEM_PYTHON3 NAMES python3 REQUIRED)
endif()
set(EXC_CAN_GOLDEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/golden)
file(MAKE_DIRECTORY ${EXC_CAN_GOLDEN_DIR})
add_test(NAME can.golden_write
         COMMAND $<TARGET_FILE:exc_can_golden> write ${EXC_CAN_GOLDEN_DIR}/golden.log ${EXC_CAN_GOLDEN_DIR}/golden.json)
set_tests_properties(can.golden_write PROPERTIES FIXTURES_SETUP can_golden LABELS "can;python")
add_test(NAME can.python_can_log
         COMMAND ${EXC_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_python_can_log.py
                 $<TARGET_FILE:exc_can_golden> ${EXC_CAN_GOLDEN_DIR}/golden.log ${EXC_CAN_GOLDEN_DIR}/golden.json
                 ${EXC_CAN_GOLDEN_DIR})
add_test(NAME can.canmatrix_dbc
         COMMAND ${EXC_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_canmatrix_dbc.py
                 ${EXC_SOURCE_DIR}/config/excavator.dbc ${EXC_CAN_GOLDEN_DIR}/golden.json)
set_tests_properties(can.python_can_log can.canmatrix_dbc PROPERTIES
                     FIXTURES_REQUIRED can_golden LABELS "can;python" TIMEOUT 60)
