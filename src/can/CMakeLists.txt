# exc_can: CanFrame, the CanBus interface, the bus registry (open_bus) with its socketcan /
# cannelloni / replay backends, the monotonic TimeSource, candump
# logs, and the J1939 codecs (SSI, SSI2, PLC command/status, CRC-8). No third-party dependencies.
add_library(exc_can STATIC
  bus_registry.cpp
  can_bus.cpp
  candump.cpp
  cannelloni.cpp
  j1939.cpp
  socketcan_bus.cpp
)
target_include_directories(exc_can PUBLIC ${EXC_INCLUDE_DIR})
target_link_libraries(exc_can PUBLIC exc_core_io PRIVATE exc_options)
# Only for the message of a sim: URL in a build without the simulator.
if(EXC_WITH_SIM)
  set_source_files_properties(bus_registry.cpp PROPERTIES COMPILE_DEFINITIONS EXC_WITH_SIM=1)
endif()
if(EXC_FUZZ)
  # Coverage and sanitizer instrumentation for the libFuzzer targets in test/fuzz.
  target_compile_options(exc_can PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer)
  target_link_options(exc_can INTERFACE -fsanitize=address,undefined)
endif()
