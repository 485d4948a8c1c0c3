selfcharge_gtest(core_tests SOURCES atomic_file_test.cpp progress_test.cpp LIBS selfcharge_core)
