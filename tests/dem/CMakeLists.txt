selfcharge_gtest(dem_tests
  SOURCES contact_test.cpp bed_test.cpp config_test.cpp charge_force_purity_test.cpp
    electrostatics_test.cpp charge_model_test.cpp
  LIBS selfcharge_dem selfcharge_io selfcharge_core)
