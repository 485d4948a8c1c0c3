# Fit engine tests (fit/): exact models, NIST StRD certified values, hard
# cases, random starts, Monte Carlo coverage, growth rate, the fit object.
# The NIST and random-start tests also call Ceres directly, to show the
# plain-LM failures the global search avoids.
find_package(Ceres REQUIRED)
file(GLOB FIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER FIT_TEST_SOURCES EXCLUDE REGEX "cli_fit_test\\.cpp$")
# The fit object (fit_json) lives in the pipeline module.
selfcharge_gtest(fit_tests SOURCES ${FIT_TEST_SOURCES}
  LIBS selfcharge_fit selfcharge_io selfcharge_pipeline Ceres::ceres)

# `selfcharge fit` end to end (needs the CLI built, hence its own executable).
if(TARGET selfcharge)
  selfcharge_gtest(fit_cli_tests SOURCES cli_fit_test.cpp LIBS selfcharge_io)
  add_dependencies(fit_cli_tests selfcharge)
endif()
