# The semi-automatic dig on a member of the plant family whose inclinometers are accelerometer-only
# (family:3, one the estimator's crossover was tuned on), closed loop, judged by the plant's truth:
# `exc-bench dig --plant family:SEED` commissions it from the installer's nominal file first and
# digs two cycles. The task must finish, its cycle (task time / cycles) must stay within CYCLE
# seconds and the mean of the cycles' largest fill fractions (the plant's own bucket content) must
# reach FILL. When control took the filter's angles with the readings correcting the moving arm at
# their predicted artefact's variance, each phase waited on an estimate that rang with the
# sensor's misreading: 22.9 s a cycle (fill 0.69). With the moving arm's estimate carried by the
# identified joint model (velocity_estimate.accelerometer_crossover_hz) it takes 11.1 s; the fill
# (0.50) is below the fused members' 0.8 goal: the bucket's depth rides on that estimate, a few
# centimetres off after a drag (docs/SENSORS.md). FILL guards against a dig that no longer cuts.
include(${CMAKE_CURRENT_LIST_DIR}/bench_run.cmake)
exc_bench_json(dig family:${SEED} ${OUT_DIR}/accelerometer_dig_family${SEED}.json _text _out)
string(JSON _fill GET "${_text}" metrics dig_bucket_fill_fraction)
string(JSON _cycle GET "${_text}" metrics dig_cycle_time_s)
message(STATUS "family:${SEED}: fill ${_fill} (at least ${FILL}), cycle ${_cycle} s (at most ${CYCLE} s)")
if(NOT _cycle GREATER 0)
  message(SEND_ERROR "family:${SEED}: the dig did not finish (cycle time ${_cycle})")
elseif(NOT _cycle LESS_EQUAL ${CYCLE})
  message(SEND_ERROR "family:${SEED}: the dig's cycle took ${_cycle} s, more than ${CYCLE} s")
endif()
if(NOT _fill GREATER_EQUAL ${FILL})
  message(SEND_ERROR "family:${SEED}: the dig filled ${_fill} of the bucket (truth), less than ${FILL}")
endif()
