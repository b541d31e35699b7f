# calib talks to the daemon through the LCM room, never through exc-teleop: no file under calib/
# includes a header of src/teleop (they are included by bare name, the room's include directory),
# and calib/CMakeLists.txt links no teleop library. The station's session (session id, echoed
# daemon time, seq) the calibration tools sign with is exc/lcm/daemon_session.hpp.
#   cmake -DCALIB_DIR=<src>/calib -DTELEOP_DIR=<src>/src/teleop -P no_teleop_dependency.cmake
file(GLOB teleop_headers RELATIVE ${TELEOP_DIR} ${TELEOP_DIR}/*.hpp)
file(GLOB_RECURSE calib_files ${CALIB_DIR}/*.cpp ${CALIB_DIR}/*.hpp)
set(bad "")
foreach(f IN LISTS calib_files)
  file(STRINGS ${f} includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"[^\"]+\"")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*" "\\1" name "${line}")
    list(FIND teleop_headers "${name}" at)
    if(NOT at EQUAL -1)
      list(APPEND bad "${f}: #include \"${name}\" (src/teleop/${name})")
    endif()
  endforeach()
endforeach()
file(READ ${CALIB_DIR}/CMakeLists.txt cmake_text)
if(cmake_text MATCHES "exc_teleop")
  list(APPEND bad "${CALIB_DIR}/CMakeLists.txt: links a teleop library")
endif()
if(bad)
  string(REPLACE ";" "\n  " text "${bad}")
  message(FATAL_ERROR "calib depends on exc-teleop:\n  ${text}")
endif()
message(STATUS "calib: no include of src/teleop, no teleop library")
