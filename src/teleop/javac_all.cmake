# Compiles every .java file under SRC into OUT against LCM_JAR (javac has no recursive mode).
file(GLOB_RECURSE _sources ${SRC}/*.java)
if(NOT _sources)
  message(FATAL_ERROR "lcm-gen --java wrote no .java files under ${SRC}")
endif()
execute_process(COMMAND ${JAVAC} -nowarn -encoding UTF-8 -cp ${LCM_JAR} -d ${OUT} ${_sources} RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "javac failed (${_rc})")
endif()
