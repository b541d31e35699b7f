# exc_can: CanFrame, the CanBus interface and its socketcan / cannelloni / replay backends, candump
# logs, and the J1939 codecs (SSI, SSI2, PLC command/status, CRC-8). No third-party dependencies.
add_library(exc_can STATIC
  can_bus.cpp
  candump.cpp
  cannelloni.cpp
  j1939.cpp
  socketcan_bus.cpp
)
target_include_directories(exc_can PUBLIC ${EXC_INCLUDE_DIR})
target_link_libraries(exc_can PRIVATE exc_options)
if(EXC_FUZZ)
  # Coverage and sanitizer instrumentation for the libFuzzer targets in test/fuzz.
  target_compile_options(exc_can PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer)
  target_link_options(exc_can INTERFACE -fsanitize=address,undefined)
endif()
