# Fit engine tests (fit/): exact models, NIST StRD certified values, hard
# cases, random starts, Monte Carlo coverage, growth rate, the CLI.
file(GLOB FIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
selfcharge_gtest(fit_tests SOURCES ${FIT_TEST_SOURCES} LIBS selfcharge_fit selfcharge_io)
