# excavatord: closed-loop scenarios on the simulated excavator (lock-step, in-process), the
# allocation guard, options and service tests, and the multi-process run.
exc_add_test(exc_daemon_test
  SOURCES
    closed_loop_test.cpp
    options_test.cpp
    plc_link_test.cpp
    pacer_test.cpp
  LIBS exc_daemon
  LABELS daemon)

# Its own binary: it interposes malloc for the whole process.
exc_add_test(exc_daemon_alloc_test SOURCES alloc_test.cpp LIBS exc_daemon LABELS daemon)
