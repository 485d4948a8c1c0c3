# imaging_speed: decode + superpose + profiles against `ffmpeg -threads 1 -f null`.
# Plain executables (they shell out to ffmpeg); results in bench/imaging/results.txt.
add_executable(imaging_speed imaging_speed.cpp)
target_link_libraries(imaging_speed PRIVATE selfcharge_imaging selfcharge_warnings)
