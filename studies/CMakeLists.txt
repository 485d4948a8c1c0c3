# Study programs: each answers one question about the model with a
# measurement (minutes to hours of CPU; not run by ctest). Their results and
# how to rerun them: studies/README.md and each folder's README.md.
# bed_state: the bed-state table of docs/dem.md (each kick reading from one
# settled state per box).
add_executable(bed_state bed_state/bed_state.cpp)
target_link_libraries(bed_state PRIVATE selfcharge_dem selfcharge_analysis selfcharge_io selfcharge_warnings)
# overlap_tail: the largest overlap of every step of a (charged) run against
# the overlap guard, for a contact stiffness scale.
add_executable(overlap_tail overlap_tail/overlap_tail.cpp)
target_link_libraries(overlap_tail PRIVATE selfcharge_dem selfcharge_io selfcharge_warnings)
# far_staleness: how the near_far far cache ages in a charged bed, and why.
add_executable(far_staleness far_staleness/far_staleness.cpp)
target_link_libraries(far_staleness PRIVATE selfcharge_dem selfcharge_io selfcharge_pipeline selfcharge_warnings)
# charging_window: a charging run's checkpoint continued with other
# electrostatics options, cost and measured error side by side.
add_executable(charging_window charging_window/charging_window.cpp)
target_link_libraries(charging_window PRIVATE selfcharge_dem selfcharge_io selfcharge_pipeline selfcharge_warnings)
# imaging_codec_study: is the H.264 slow-decay bias the codec's or the method's?
# (shells out to ffmpeg; results in studies/h264_bias/results.txt).
add_executable(imaging_codec_study h264_bias/codec_study.cpp)
target_include_directories(imaging_codec_study PRIVATE ${CMAKE_SOURCE_DIR}/tests/imaging)
target_link_libraries(imaging_codec_study PRIVATE selfcharge_imaging selfcharge_fit selfcharge_warnings)
