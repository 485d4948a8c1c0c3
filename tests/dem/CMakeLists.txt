selfcharge_gtest(dem_tests
  SOURCES contact_test.cpp bed_test.cpp config_test.cpp charge_force_purity_test.cpp
    electrostatics_test.cpp charge_model_test.cpp kick_test.cpp
  LIBS selfcharge_dem selfcharge_io selfcharge_core)

# SIGINT/SIGTERM: stop within a second, keep the checkpoint, resume bit-identically.
if(TARGET selfcharge)
  add_test(NAME DemCli.InterruptKeepsTheCheckpointAndResumesBitIdentically
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.py)
  set_tests_properties(DemCli.InterruptKeepsTheCheckpointAndResumesBitIdentically PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>" TIMEOUT 600)
endif()
