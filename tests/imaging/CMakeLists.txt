find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
selfcharge_gtest(imaging_tests SOURCES profile_test.cpp superpose_test.cpp real_footage_test.cpp video_reader_test.cpp
  LIBS selfcharge_imaging ${OpenCV_LIBS})
target_include_directories(imaging_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# The chain against synthetic videos' truth needs the fit as well.
selfcharge_gtest(imaging_analysis_tests SOURCES analysis_test.cpp
  LIBS selfcharge_imaging selfcharge_fit)
