# Commissioning identifies the valves' timing, judged by the plant's truth: runs
# `exc-bench valve_timing --plant PLANT --json JSON` (the whole commissioning through the in-process
# daemon: arm, sweeps, then collect-timing and fit-timing) and checks the worst error over joints and
# directions against the plant's ValveConfig, and the commissioning's motion time.
file(REMOVE ${JSON})
execute_process(COMMAND ${BENCH} valve_timing --plant ${PLANT} --json ${JSON} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exc-bench valve_timing --plant ${PLANT} exited with ${rc}")
endif()
execute_process(COMMAND ${PYTHON} -c "
import json, sys
m = json.load(open(sys.argv[1]))['metrics']
bounds = {'valve_dead_time_error_s': 0.05, 'valve_lag_error_s': 0.09, 'valve_hysteresis_error': 0.012,
          'valve_deadzone_error': 0.04, 'commission_motion_s': 600.0}
bad = [f'{k} = {m[k]:.4f} > {b}' for k, b in bounds.items() if not m[k] <= b]
print({k: round(m[k], 4) for k in bounds})
sys.exit('; '.join(bad) if bad else 0)
" ${JSON} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "valve timing on ${PLANT} outside its bounds")
endif()
