# Slow lines at the dead-zone edge, closed loop on members of the plant family, judged by the
# plant's truth: `exc-bench trajectory --plant family:SEED` (commissioned from the installer's
# nominal file first, as a user would) draws a horizontal and a vertical tip line at 0.15 m/s,
# where the boom is asked for 0.005-0.03 rad/s (below what its fitted dead-zone edge gives), and
# the max distance of the true tip to the path must stay within BOUND metres on every seed.
# Without the velocity stage's low-speed dither (gains.velocity_dither) these lines missed by
# 0.031-0.051 m on such plants (docs/CONTROL.md).
foreach(_seed ${SEEDS})
  set(_json ${OUT_DIR}/slow_line_family${_seed}.json)
  file(REMOVE ${_json})
  execute_process(COMMAND ${BENCH} trajectory --plant family:${_seed} --json ${_json}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "exc-bench trajectory --plant family:${_seed} exited with ${rc}: ${err}")
  endif()
  file(READ ${_json} _text)
  foreach(_line horizontal vertical)
    string(JSON _v GET "${_text}" metrics line_${_line}_max_tip_error_m)
    message(STATUS "family:${_seed} ${_line} line: max tip error ${_v} m (bound ${BOUND} m)")
    if(NOT _v LESS_EQUAL ${BOUND})
      message(SEND_ERROR "family:${_seed}: the ${_line} slow line missed by ${_v} m (truth), more than ${BOUND} m")
    endif()
  endforeach()
endforeach()
