# exc_rig: the daemon's ControlLoop in lock-step with the simulated plant over CAN frames (and the
# plant driven open-loop by PLC frames), include/exc/rig. exc-bench, the daemon's closed-loop and
# wire tests and the calibration tests build their daemon with it: one rig, so a figure and the
# test that holds it run the same loop the same way. Needs the simulator (EXC_WITH_SIM).
add_library(exc_rig STATIC
  lockstep_rig.cpp   # LockstepRig, WireRig, RigLink (the calibration procedures' link), PlcRig
  plant_source.cpp   # a plant file, a name or family:SEED; the soil switched off
)
target_include_directories(exc_rig PUBLIC ${EXC_INCLUDE_DIR})
target_link_libraries(exc_rig PUBLIC exc_daemon exc_sim exc_calib_collect exc_lcm exc_core exc_can PRIVATE exc_options)
