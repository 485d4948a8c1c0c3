# The dem job's file formats (pipeline/src/dem/): checkpoint.h5 round trips.
selfcharge_gtest(pipeline_tests SOURCES checkpoint_test.cpp LIBS selfcharge_pipeline)
