# exc_sim tests: plant file validation, linkage and kinematics against MuJoCo and the arm model,
# hydraulics (dead zone, lag, flow sharing), stroke times and holding, inclinometers, PLC
# emulator, SimBus (faults, determinism, allocation-free hot path) and a speed figure.
exc_add_test(exc_sim_plant_config_test SOURCES plant_config_test.cpp LIBS exc_sim yaml-cpp LABELS sim)
exc_add_test(exc_sim_linkage_test SOURCES linkage_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_hydraulics_test SOURCES hydraulics_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_plant_test SOURCES plant_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_inclinometer_test SOURCES inclinometer_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_plc_emulator_test SOURCES plc_emulator_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_sim_bus_test SOURCES sim_bus_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_plant_family_test SOURCES plant_family_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_truth_csv_test SOURCES truth_csv_test.cpp LIBS exc_sim LABELS sim)
exc_add_test(exc_sim_soil_test SOURCES soil_test.cpp LIBS exc_sim exc_can LABELS sim)
# The daemon filter's accelerometer artefact model against the plant's MuJoCo accelerometers.
exc_add_test(exc_sim_accelerometer_artefact_test SOURCES accelerometer_artefact_test.cpp LIBS exc_sim exc_core LABELS sim)
