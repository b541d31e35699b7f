# libFuzzer targets for every parser of outside input (configured only with -DEXC_FUZZ=ON and
# clang; run by test/fuzz/run_fuzzers.sh, seed corpora in test/fuzz/corpus/<target>/, dictionaries
# in test/fuzz/dict/):
#   CAN frames and logs (exc_can)      ssi2 ssi ari plc cannelloni candump
#   config files (the config engine)   machine_yaml plant_yaml daemon_yaml
#   exc-teleop input                   teleop_script (script, task words, --js-axes, joystick, keys)
#   LCM commands (decode -> gate)      lcm_commands
#   calibration data files             calib_data
# exc_can is instrumented from src/can/CMakeLists.txt; the other rooms' libraries are instrumented
# here (coverage for libFuzzer, ASan + UBSan), so that only the fuzz build sees these flags.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "EXC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(_exc_fuzz_instrument -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
foreach(lib exc_core exc_control exc_lcm exc_cli exc_teleop_input exc_daemon exc_sim exc_calib)
  if(TARGET ${lib})
    target_compile_options(${lib} PRIVATE ${_exc_fuzz_instrument})
  endif()
endforeach()

add_custom_target(exc_fuzzers)
function(exc_add_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} exc_options)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(exc_fuzzers fuzz_${name})
endfunction()

foreach(name ssi2 ssi ari plc cannelloni candump)
  exc_add_fuzzer(${name} exc_can)
endforeach()
exc_add_fuzzer(machine_yaml exc_core)
if(TARGET exc_sim)
  exc_add_fuzzer(plant_yaml exc_sim)
endif()
exc_add_fuzzer(daemon_yaml exc_daemon)
exc_add_fuzzer(teleop_script exc_teleop_input)
exc_add_fuzzer(lcm_commands exc_lcm)
exc_add_fuzzer(calib_data exc_calib)

# Writes the LCM target's seed records (test/fuzz/corpus/lcm_commands/, committed): not a fuzzer.
add_executable(fuzz_lcm_seeds fuzz_lcm_seeds.cpp)
target_link_libraries(fuzz_lcm_seeds PRIVATE exc_lcm exc_options)
target_link_options(fuzz_lcm_seeds PRIVATE -fsanitize=address,undefined)  # exc_lcm is instrumented
