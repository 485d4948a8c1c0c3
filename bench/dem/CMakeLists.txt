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
# far_staleness: how the near_far far cache ages in a charged bed, and why
# (docs/charging.md, "The stale far cache"; not run by ctest).
add_executable(far_staleness far_staleness.cpp)
target_link_libraries(far_staleness PRIVATE selfcharge_dem selfcharge_io selfcharge_pipeline selfcharge_warnings)
# charging_window: a charging run's checkpoint continued with other
# electrostatics options, cost and measured error side by side (not run by ctest).
add_executable(charging_window charging_window.cpp)
target_link_libraries(charging_window PRIVATE selfcharge_dem selfcharge_io selfcharge_pipeline selfcharge_warnings)
