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

# References that lead outside the repository (ticket numbers, a design document or shared folder
# that is not in it, absolute paths of this machine): check_references.sh explains the rules. The
# self-test plants one of each in a scratch tree and requires every one to be named.
add_test(NAME style.references
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_references.sh ${EXC_SOURCE_DIR})
set_tests_properties(style.references PROPERTIES LABELS style TIMEOUT 120)
add_test(NAME style.references_selftest
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_references_selftest.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_references.sh)
set_tests_properties(style.references_selftest PROPERTIES LABELS style TIMEOUT 60)

# docs/CONFIG.md, the reference of every key of the machine, plant and daemon config files, is
# generated from their schemas by exc-config-reference; style.config_reference fails when the
# committed page differs from what the schemas say (`cmake --build build --target config-reference`
# regenerates it).
if(TARGET exc_sim AND TARGET exc_daemon)
  add_executable(exc-config-reference config_reference_main.cpp)
  target_link_libraries(exc-config-reference PRIVATE exc_daemon exc_sim exc_core)
  add_custom_target(config-reference
                    COMMAND exc-config-reference --out ${EXC_SOURCE_DIR}/docs/CONFIG.md
                    COMMENT "Writing docs/CONFIG.md from the config schemas")
  add_test(NAME style.config_reference
           COMMAND exc-config-reference --check ${EXC_SOURCE_DIR}/docs/CONFIG.md)
  set_tests_properties(style.config_reference PROPERTIES LABELS "style;docs" TIMEOUT 60)
endif()

# The figures README.md quotes against the generated docs/RESULTS.md and docs/results/*.json
# (check_readme_figures.py says what it reads); the self-test plants a wrong figure of each kind.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME style.readme_figures
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_figures.py ${EXC_SOURCE_DIR})
  set_tests_properties(style.readme_figures PROPERTIES LABELS "style;docs" TIMEOUT 60)
  add_test(NAME style.readme_figures_selftest
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_figures_selftest.sh ${EXC_SOURCE_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_figures.py)
  set_tests_properties(style.readme_figures_selftest PROPERTIES LABELS "style;docs" TIMEOUT 60)
endif()

# Every `page.md "Section"` citation names a section the page has (check_section_citations.py).
if(Python3_Interpreter_FOUND)
  add_test(NAME style.section_citations
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_section_citations.py ${EXC_SOURCE_DIR})
  set_tests_properties(style.section_citations PROPERTIES LABELS "style;docs" TIMEOUT 60)
endif()

# Where things live (docs/ARCHITECTURE.md "Rooms"): nothing installed from test/, one rule for the
# LCM Java jar, exc_cli in its own room, one lock-step rig (check_rooms.py says what it reads).
if(Python3_Interpreter_FOUND)
  add_test(NAME style.rooms
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_rooms.py ${EXC_SOURCE_DIR})
  set_tests_properties(style.rooms PROPERTIES LABELS style TIMEOUT 60)
endif()

# docs/ARCHITECTURE.md's picture of the rooms (which library links which) is drawn from the
# CMakeLists; style.architecture_links fails when a link changes and the picture does not.
add_test(NAME style.architecture_links
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture_links.py ${EXC_SOURCE_DIR})
set_tests_properties(style.architecture_links PROPERTIES LABELS style TIMEOUT 60)
