# Test suites, one folder per module. selfcharge_gtest(NAME SOURCES... LIBS ...)
# builds a GoogleTest executable and registers its tests with ctest.
function(selfcharge_gtest name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main selfcharge_warnings)
  target_compile_definitions(${name} PRIVATE
    SELFCHARGE_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
    SELFCHARGE_BIN="${CMAKE_BINARY_DIR}/bin/selfcharge")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(suite core io imaging fit turing dem analysis pipeline compare cli hardening viewers install determinism python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()
