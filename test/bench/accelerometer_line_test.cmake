# Accelerometer-only inclinometers, closed loop on a member of the plant family that drew them
# (family:4, one of the members the crossover velocity_estimate.accelerometer_crossover_hz was
# chosen on, with family:3, 8 and 25), judged by the plant's truth. `exc-bench calibration` and `exc-bench trajectory
# --plant family:SEED` commission it from the installer's nominal file first, through the
# in-process daemon (both calibration procedures and the valve timing, as a user would); then:
#   - the daemon's tip estimate over 50 still poses must be within TIP_BOUND of the truth (it
#     was metres off: the joint Kalman filter kept discounting the readings of a still arm as
#     acceleration, docs/SENSORS.md);
#   - the horizontal and vertical lines must each finish ("goal reached": before the estimate of a
#     moving arm rode on the identified joint model, both broke off on the path tolerance, the
#     boom limit-cycling at +-0.2 rad/s and ~1 Hz against a planned -0.014 rad/s, and the vertical
#     one missed by 0.83 m) and miss by at most LINE_BOUND (truth). The bound is what the
#     model-dominant estimate reaches with a quarter to spare (0.39 / 0.07 m on family:4, 0.12 /
#     0.21 m on family:3, 0.27 / 0.14 m on family:25), not the 0.02 m goal the fused members
#     approach: while the arm moves, the readings correct the joint model only below
#     velocity_estimate.accelerometer_crossover_hz (0.05 Hz, a 3.2 s time constant), so a joint model
#     a few per cent off in speed drifts the tip by decimetres over a line (docs/SENSORS.md).
include(${CMAKE_CURRENT_LIST_DIR}/bench_run.cmake)
exc_bench_json(calibration family:${SEED} ${OUT_DIR}/accelerometer_calibration_family${SEED}.json _text _out)
string(JSON _tip GET "${_text}" metrics tip_error_mean_m)
message(STATUS "family:${SEED}: still tip error ${_tip} m (bound ${TIP_BOUND} m)")
if(NOT _tip LESS_EQUAL ${TIP_BOUND})
  message(SEND_ERROR "family:${SEED}: the daemon's still tip estimate is ${_tip} m off the truth, more than ${TIP_BOUND} m")
endif()
exc_bench_json(trajectory family:${SEED} ${OUT_DIR}/accelerometer_trajectory_family${SEED}.json _text out)
foreach(_line horizontal vertical)
  string(JSON _v ERROR_VARIABLE _missing GET "${_text}" metrics line_${_line}_max_tip_error_m)
  if(_missing OR _v STREQUAL "" OR _v STREQUAL "null")
    message(SEND_ERROR "family:${SEED}: the ${_line} line gave no figure")
    continue()
  endif()
  message(STATUS "family:${SEED} ${_line} line: max tip error ${_v} m")
  if(DEFINED LINE_BOUND)
    if(NOT _v LESS_EQUAL ${LINE_BOUND})
      message(SEND_ERROR "family:${SEED}: the ${_line} line missed by ${_v} m (truth), more than ${LINE_BOUND} m")
    endif()
  endif()
endforeach()
foreach(_line "horizontal line" "vertical line")
  string(REGEX MATCH "${_line}[^\n]*" _row "${out}")
  message(STATUS "family:${SEED}: ${_row}")
  if(NOT _row MATCHES "goal reached")
    message(SEND_ERROR "family:${SEED}: the ${_line} did not finish: ${_row}")
  endif()
endforeach()
