# exc-view: the guidance page for a browser on the station or the cab screen (docs/TELEOP.md "The
# guidance page"). Everything but main() lives in a library so test/view tests it in process.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # Debian's libcpp-httplib-dev
find_package(nlohmann_json 3 REQUIRED)

set(_page_cpp ${CMAKE_CURRENT_BINARY_DIR}/page_html.cpp)
add_custom_command(
  OUTPUT ${_page_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/page.html -DOUT=${_page_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page.html ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "exc-view: embedding page.html"
  VERBATIM)

add_library(exc_view STATIC
  view_model.cpp   # EXC_STATE / EXC_TASK_STATUS / EXC_GUIDANCE -> one JSON frame
  view_server.cpp  # LCM thread, HTTP: the page, /events (server-sent events), /frame.json
  ${_page_cpp})
target_include_directories(exc_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exc_view PUBLIC exc_lcm exc_teleop_input PRIVATE PkgConfig::HTTPLIB
                      nlohmann_json::nlohmann_json exc_options)

add_executable(exc-view view_main.cpp)
target_link_libraries(exc-view PRIVATE exc_view exc_cli exc_options)
install(TARGETS exc-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
