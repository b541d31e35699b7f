# The service unit's lock-down (docs/RELIABILITY.md): its systemd-analyze exposure and verify, and its
# system call filter against what the daemon really calls. Label "service".
add_test(NAME service.unit_security
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/unit_security.sh ${EXC_SOURCE_DIR}/config/systemd/excavatord.service
                 $<TARGET_FILE:excavatord> 2.0)
set_tests_properties(service.unit_security PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS service)
if(EXC_WITH_SIM)
  add_test(NAME service.syscall_filter
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/syscalls_test.sh ${EXC_SOURCE_DIR}/config/systemd/excavatord.service
                   $<TARGET_FILE:excavatord> 3)
  set_tests_properties(service.syscall_filter PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "service;netns"
                       RUN_SERIAL TRUE)
endif()
