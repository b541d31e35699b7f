# excavatord: the control daemon (100 Hz as shipped: the machine file's plc.command_period_s).
# exc_daemon holds the loop and its parts so that tests drive the same code the service runs;
# main.cpp is a thin wrapper.
find_package(CLI11 CONFIG REQUIRED)  # options.cpp, through exc_cli (src/cli)

add_library(exc_daemon STATIC
  bus_backends.cpp
  control_loop.cpp
  task_runner.cpp
  daemon_config.cpp
  daemon.cpp
  guidance.cpp
  loop_mapping.cpp
  loop_runner.cpp
  notify.cpp
  options.cpp
  pacer.cpp
  plant_thread_bus.cpp
  session_log.cpp
  plc_link.cpp
  sensor_frontend.cpp
)
target_include_directories(exc_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(exc_daemon PRIVATE
  EXC_SOURCE_DIR="${EXC_SOURCE_DIR}"
  EXC_INSTALL_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}"
  EXC_VERSION="${PROJECT_VERSION}")
target_link_libraries(exc_daemon
  PUBLIC exc_planning exc_control exc_can exc_lcm exc_core
  PRIVATE PkgConfig::SYSTEMD PkgConfig::SODIUM Threads::Threads exc_cli exc_options)
# The simulator is one bus backend among others, registered by bus_backends.cpp alone; without it
# (-DEXC_WITH_SIM=OFF, the cab PC build) excavatord links neither MuJoCo nor GL. PRIVATE: users of
# exc_daemon that want the simulator's API (tests, exc-bench) link exc_sim themselves.
if(EXC_WITH_SIM)
  target_link_libraries(exc_daemon PRIVATE exc_sim)
  # options.cpp: the build's defaults (options.hpp, BuildDefaults): the simulator, or the machine's bus.
  set_source_files_properties(bus_backends.cpp options.cpp PROPERTIES COMPILE_DEFINITIONS EXC_WITH_SIM=1)
endif()

add_executable(excavatord main.cpp)
target_compile_definitions(excavatord PRIVATE EXC_VERSION="${PROJECT_VERSION}")
target_link_libraries(excavatord PRIVATE exc_daemon exc_options)
install(TARGETS excavatord RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# exc-log: a session log of excavatord --log into CSV per channel and plots (plot_log.py).
add_executable(exc-log exc_log_main.cpp)
target_compile_definitions(exc-log PRIVATE
  EXC_LOG_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_log.py"
  EXC_LOG_INSTALLED_PLOT_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/plot_log.py")
target_link_libraries(exc-log PRIVATE exc_lcm exc_can exc_core_io exc_cli exc_options)
install(TARGETS exc-log RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS plot_log.py DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord)
