# selfcharge_compare: measured decay rates against simulated rate maps
# (docs/design.md §7): the measurement readers (analyze directory, fit JSON), the
# rate-map reader (sweep and turing --map files), the unit conventions, the
# consistent region and the iso-lines of the report. It computes; the compare
# job in pipeline/ writes the report.
add_library(selfcharge_compare STATIC
  src/measurement.cpp src/rate_map.cpp src/consistency.cpp src/contour.cpp src/plots.cpp
  src/calibrate.cpp)
target_include_directories(selfcharge_compare PUBLIC include)
target_link_libraries(selfcharge_compare PUBLIC selfcharge_core selfcharge_io PRIVATE selfcharge_warnings)
