# dem_benchmark: particle-steps/s of the agitated 1000-grain bed (not run by
# ctest). run_lammps_compare.sh runs it beside LAMMPS gran/hooke/history.
add_executable(dem_benchmark dem_benchmark.cpp)
target_link_libraries(dem_benchmark PRIVATE selfcharge_dem selfcharge_pipeline benchmark::benchmark selfcharge_warnings)
# electrostatics_benchmark: direct sum vs near_far, time against force error on
# a 1000-grain agitated bed (not run by ctest); results in docs/charging.md.
add_executable(electrostatics_benchmark electrostatics_benchmark.cpp)
target_link_libraries(electrostatics_benchmark PRIVATE selfcharge_dem benchmark::benchmark selfcharge_warnings)
# bed_state: the bed-state table of docs/dem.md (each kick reading from one
# settled state per box; not run by ctest, minutes per reading).
add_executable(bed_state bed_state.cpp)
target_link_libraries(bed_state PRIVATE selfcharge_dem selfcharge_io selfcharge_warnings)
# overlap_tail: the largest overlap of every step of a (charged) run against
# the overlap guard, for a contact stiffness scale (docs/dem.md; not run by ctest).
add_executable(overlap_tail overlap_tail.cpp)
target_link_libraries(overlap_tail PRIVATE selfcharge_dem selfcharge_io selfcharge_warnings)
