# imaging_codec_study: is the H.264 slow-decay bias the codec's or the method's?
# imaging_speed: decode + superpose + profiles against `ffmpeg -threads 1 -f null`.
# Plain executables (they shell out to ffmpeg); results in bench/imaging/results.txt.
add_executable(imaging_codec_study codec_study.cpp)
target_include_directories(imaging_codec_study PRIVATE ${CMAKE_SOURCE_DIR}/tests/imaging)
target_link_libraries(imaging_codec_study PRIVATE selfcharge_imaging selfcharge_fit selfcharge_warnings)
add_executable(imaging_speed imaging_speed.cpp)
target_link_libraries(imaging_speed PRIVATE selfcharge_imaging selfcharge_warnings)
