# exc_sim: the simulated excavator. A MuJoCo 2.2 model generated from a plant YAML (the truth),
# valve-controlled hydraulics, inclinometers and a PLC emulator speaking the real CAN frames,
# fault injection, and SimBus (the in-process, lock-step `sim` bus). exc-sim serves the same
# plant in real time behind a cannelloni UDP bus.
# Debian's libmujoco-dev 2.2.2 exports /usr/include/libqhull_r/ as an include directory without
# depending on libqhull-dev; CMake refuses non-existent imported include paths, so drop the ones
# that are missing (MuJoCo's public headers do not need qhull).
get_target_property(_exc_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
if(_exc_mj_inc)
  set(_exc_mj_inc_ok "")
  foreach(_d IN LISTS _exc_mj_inc)
    if(EXISTS "${_d}")
      list(APPEND _exc_mj_inc_ok "${_d}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_exc_mj_inc_ok}")
endif()

add_library(exc_sim STATIC
  src/plant_config.cpp
  src/linkage.cpp
  src/hydraulics.cpp
  src/plant.cpp
  src/soil.cpp
  src/plant_family.cpp
  src/inclinometer.cpp
  src/plc_emulator.cpp
  src/sim_bus.cpp
  src/truth_csv.cpp
)
target_include_directories(exc_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(exc_sim PUBLIC exc_can exc_core mujoco::mujoco PRIVATE yaml-cpp exc_options)
target_compile_definitions(exc_sim PRIVATE
  EXC_SIM_SOURCE_PLANT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plants"
  EXC_SIM_INSTALLED_PLANT_DIR="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/plants")

find_package(CLI11 CONFIG REQUIRED)  # exc-sim's command line, through exc_cli (src/cli)
add_executable(exc-sim exc_sim_main.cpp)
# The program (not the library) publishes EXC_SIM_TRUTH, so exc_sim itself stays free of LCM.
target_link_libraries(exc-sim PRIVATE exc_sim exc_lcm exc_cli exc_options)
target_compile_definitions(exc-sim PRIVATE
  EXC_SIM_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_plant.py"
  EXC_SIM_INSTALLED_PLOT_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/excavatord/plot_plant.py")

install(TARGETS exc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES plants/ze205e.yaml plants/xe75d.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord/plants)
install(PROGRAMS plot_plant.py DESTINATION ${CMAKE_INSTALL_DATADIR}/excavatord)
