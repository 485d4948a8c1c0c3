# Fit engine tests (fit/): exact models, NIST StRD certified values, hard
# cases, random starts, Monte Carlo coverage, growth rate.
# The NIST test also calls Ceres directly, to show the plain-LM failure the
# global search avoids.
find_package(Ceres REQUIRED)
file(GLOB FIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
selfcharge_gtest(fit_tests SOURCES ${FIT_TEST_SOURCES} LIBS selfcharge_fit selfcharge_io Ceres::ceres)
