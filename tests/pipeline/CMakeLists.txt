# The pipeline's own computations (observables of the DEM writers).
selfcharge_gtest(pipeline_tests SOURCES observables_test.cpp LIBS selfcharge_pipeline)
target_include_directories(pipeline_tests PRIVATE ${CMAKE_SOURCE_DIR}/pipeline/src)
