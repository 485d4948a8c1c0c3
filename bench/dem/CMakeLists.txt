# dem_benchmark: particle-steps/s of the agitated 1000-grain bed (not run by
# ctest). run_lammps_compare.sh runs it beside LAMMPS gran/hooke/history.
add_executable(dem_benchmark dem_benchmark.cpp)
target_link_libraries(dem_benchmark PRIVATE selfcharge_dem selfcharge_pipeline benchmark::benchmark selfcharge_warnings)
# electrostatics_benchmark: direct sum vs near_far, time against force error on
# a 1000-grain agitated bed (not run by ctest); results in docs/charging.md.
add_executable(electrostatics_benchmark electrostatics_benchmark.cpp)
target_link_libraries(electrostatics_benchmark PRIVATE selfcharge_dem benchmark::benchmark selfcharge_warnings)
