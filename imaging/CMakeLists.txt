# selfcharge_imaging: frames in, heights out. OpenCV is private to this module.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
file(GLOB IMAGING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(selfcharge_imaging STATIC ${IMAGING_SOURCES})
target_include_directories(selfcharge_imaging PUBLIC include)
target_include_directories(selfcharge_imaging SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
find_package(Threads REQUIRED)
# FFmpeg's libav API for the video reader (libav_reader.cpp, the only TU
# that includes it): the luma plane without OpenCV's BGR round trip.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)
find_package(TIFF REQUIRED)  # the ImageJ TIFF stack (tiff_stack.cpp)
target_link_libraries(selfcharge_imaging PUBLIC selfcharge_core PRIVATE ${OpenCV_LIBS} TIFF::TIFF PkgConfig::LIBAV Threads::Threads selfcharge_warnings)
