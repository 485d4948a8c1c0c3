find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
selfcharge_gtest(imaging_tests SOURCES profile_test.cpp superpose_test.cpp real_footage_test.cpp video_reader_test.cpp
  large_buffer_test.cpp
  LIBS selfcharge_imaging ${OpenCV_LIBS})
target_include_directories(imaging_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# Private headers of imaging (png_writer.hpp: the strip's encoder against imencode).
target_include_directories(imaging_tests PRIVATE ${CMAKE_SOURCE_DIR}/imaging/src)
# The chain against synthetic videos' truth needs the fit as well.
selfcharge_gtest(imaging_analysis_tests SOURCES analysis_test.cpp
  LIBS selfcharge_imaging selfcharge_fit)
