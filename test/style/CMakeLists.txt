# Style gates over the whole source tree (not one room's code): formatting against the root
# .clang-format. Skipped (exit 77) when clang-format is not installed.
find_program(EXC_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(NOT EXC_CLANG_FORMAT)
  message(STATUS "clang-format not found: style.clang_format will be skipped")
  set(EXC_CLANG_FORMAT clang-format)
endif()
add_test(NAME style.clang_format
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${EXC_SOURCE_DIR} ${EXC_CLANG_FORMAT})
set_tests_properties(style.clang_format PROPERTIES LABELS style SKIP_RETURN_CODE 77 TIMEOUT 120)
