# exc-view, the guidance page (label "view"): its frame in process, and the page in headless
# Chromium against excavatord and the simulated plant (labels "view;netns", as the teleop process
# tests: CI runs both, the fresh root too, where .ci/apt-packages.txt installs chromium).
find_package(nlohmann_json 3 REQUIRED)
exc_add_test(view_model_test SOURCES view_model_test.cpp LIBS exc_view exc_daemon nlohmann_json::nlohmann_json LABELS view)

# Every EXC_STATE as the daemon published it, for the browser test to judge the page by.
add_executable(view_probe view_probe.cpp)
target_link_libraries(view_probe PRIVATE exc_lcm exc_options)
if(EXC_WITH_SIM)
  add_test(NAME view.browser_e2e
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.sh ${CMAKE_BINARY_DIR} ${EXC_SOURCE_DIR}
                   $<TARGET_FILE:view_probe> ${CMAKE_CURRENT_BINARY_DIR}/browser_out)
  set_tests_properties(view.browser_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 150 RUN_SERIAL TRUE
                       LABELS "view;netns")
endif()
