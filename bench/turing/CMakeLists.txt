# Speed against error of the Turing solvers (not run by ctest; see docs/turing.md).
add_executable(turing_benchmark turing_benchmark.cpp)
target_link_libraries(turing_benchmark PRIVATE selfcharge_turing selfcharge_pipeline benchmark::benchmark selfcharge_warnings)
