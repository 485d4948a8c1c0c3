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
find_package(PNG REQUIRED)   # superpositions.png (strip.cpp), without OpenCV's imgcodecs
# Only OpenCV's core and imgproc are linked: imgcodecs and videoio (and the
# ~250 libraries they pull in) sit in the selfcharge_opencv_io module below,
# loaded with dlopen when an image sequence, the OpenCV video reader or
# synth's writers need them (src/opencv_io.hpp).
target_link_libraries(selfcharge_imaging PUBLIC selfcharge_core
  PRIVATE opencv_core opencv_imgproc TIFF::TIFF PNG::PNG PkgConfig::LIBAV Threads::Threads
          ${CMAKE_DL_LIBS} selfcharge_warnings)

# The module sits at <prefix>/<libdir>/selfcharge/ when installed and at the
# same place relative to bin/ in the build tree, so every executable finds it
# from its own directory.
include(GNUInstallDirs)
set(SELFCHARGE_OPENCV_IO_DEST ${CMAKE_INSTALL_LIBDIR}/selfcharge)
set(SELFCHARGE_OPENCV_IO_BUILD_DIR ${CMAKE_BINARY_DIR}/${SELFCHARGE_OPENCV_IO_DEST})
file(RELATIVE_PATH SELFCHARGE_OPENCV_IO_RELDIR ${CMAKE_BINARY_DIR}/bin ${SELFCHARGE_OPENCV_IO_BUILD_DIR})
add_library(selfcharge_opencv_io MODULE src/opencv_io/module.cpp)
set_target_properties(selfcharge_opencv_io PROPERTIES PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${SELFCHARGE_OPENCV_IO_BUILD_DIR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(selfcharge_opencv_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(selfcharge_opencv_io PRIVATE opencv_core opencv_imgcodecs opencv_videoio selfcharge_warnings)
target_compile_definitions(selfcharge_imaging PRIVATE
  SELFCHARGE_OPENCV_IO_NAME="$<TARGET_FILE_NAME:selfcharge_opencv_io>"
  SELFCHARGE_OPENCV_IO_RELDIR="${SELFCHARGE_OPENCV_IO_RELDIR}"
  SELFCHARGE_OPENCV_IO_BUILD_DIR="${SELFCHARGE_OPENCV_IO_BUILD_DIR}"
  SELFCHARGE_OPENCV_IO_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/selfcharge")
# Whatever links imaging gets the module built beside it.
add_dependencies(selfcharge_imaging selfcharge_opencv_io)
install(TARGETS selfcharge_opencv_io LIBRARY DESTINATION ${SELFCHARGE_OPENCV_IO_DEST})
