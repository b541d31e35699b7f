# One folder of tests per room; each folder's CMakeLists.txt is owned by that room.
add_subdirectory(core)
add_subdirectory(can)
add_subdirectory(control)
add_subdirectory(planning)  # exc_planning: paths, time scaling, dig and grade planners
add_subdirectory(lcm)
add_subdirectory(teleop)  # exc-teleop, the operator station (its units, tmux, joystick FIFO, end to end)
add_subdirectory(view)    # exc-view, the guidance page (its frame, the page in headless Chromium)
if(EXC_WITH_SIM)
  add_subdirectory(sim)
endif()
add_subdirectory(daemon)  # its closed-loop tests need the simulator; the others run without
add_subdirectory(packaging)
add_subdirectory(cli)       # the programs' command lines (exc_cli)
add_subdirectory(calib)     # exc_calib (its simulated-plant tests need the simulator)
if(EXC_WITH_SIM)
  add_subdirectory(bench)   # exc-bench (src/bench): its smoke runs and the figures' checks
endif()
add_subdirectory(service)   # the systemd unit's lock-down (systemd-analyze, strace)
add_subdirectory(style)
add_subdirectory(fresh)
