# selfcharge_pipeline: the whole job behind each command (analyze, turing,
# dem) as a library function taking an Options struct. The CLI and the
# benchmarks call the same functions; the writers that turn simulator output
# into HDF5/H5MD/XDMF/plots/summary.json live here, on top of io/.
add_library(selfcharge_pipeline STATIC
  src/version.cpp src/fit_json.cpp
  src/analyze.cpp src/analyze_plots.cpp
  src/turing.cpp src/turing_plots.cpp
  src/dem.cpp src/dem_output.cpp src/dem_observables.cpp src/dem_charging.cpp)
target_include_directories(selfcharge_pipeline PUBLIC include)
target_link_libraries(selfcharge_pipeline
  PUBLIC selfcharge_core selfcharge_io selfcharge_imaging selfcharge_fit selfcharge_turing
         selfcharge_dem
  PRIVATE selfcharge_warnings)
