selfcharge_gtest(io_tests SOURCES h5_test.cpp table_test.cpp plot_test.cpp LIBS selfcharge_io)
