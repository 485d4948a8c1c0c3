# Fuzzing (docs/fuzz.md). The harnesses (harness/) call the real library
# entry points; they are built in every configuration, so that the normal
# test suite replays the seed corpus and the regression inputs
# (fuzz_regression_tests). With SELFCHARGE_FUZZ (the `fuzz` preset, clang)
# the libFuzzer executables fuzz_<target> are built too; `make fuzz` runs them.
add_library(selfcharge_fuzz_harness STATIC
  harness/harness.cpp harness/config_toml.cpp harness/csv.cpp harness/imaging.cpp
  harness/measurement.cpp)
target_include_directories(selfcharge_fuzz_harness PUBLIC harness)
target_link_libraries(selfcharge_fuzz_harness
  PUBLIC selfcharge_core
  PRIVATE selfcharge_dem selfcharge_sweep selfcharge_io selfcharge_fit selfcharge_imaging
          selfcharge_compare selfcharge_warnings)

selfcharge_gtest(fuzz_regression_tests SOURCES regression_test.cpp LIBS selfcharge_fuzz_harness)
target_compile_definitions(fuzz_regression_tests PRIVATE SELFCHARGE_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

if(SELFCHARGE_FUZZ)
  set(targets config_toml csv video frames measurement)
  foreach(t ${targets})
    add_executable(fuzz_${t} targets/fuzz_target.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE SELFCHARGE_FUZZ_RUN=run_${t})
    target_link_libraries(fuzz_${t} PRIVATE selfcharge_fuzz_harness)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    list(APPEND fuzzers fuzz_${t})
  endforeach()
  add_custom_target(fuzzers DEPENDS ${fuzzers})
endif()
