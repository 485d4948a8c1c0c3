# selfcharge_pipeline: the whole job behind each command (analyze, turing,
# dem) as a library function taking an Options struct. The CLI and the
# benchmarks call the same functions; the writers that turn simulator output
# into HDF5/H5MD/XDMF/plots/summary.json live here, on top of io/.
add_library(selfcharge_pipeline STATIC
  src/version.cpp src/fit_json.cpp
  src/analyze.cpp src/analyze_plots.cpp
  src/turing.cpp src/turing_plots.cpp src/turing_rate.cpp
  src/dem/job.cpp src/dem/stream.cpp src/dem/checkpoint_io.cpp src/dem/finish.cpp src/dem/summary.cpp
  src/dem/plots.cpp src/dem/xdmf.cpp
  src/compare.cpp src/compare_report.cpp)
target_include_directories(selfcharge_pipeline PUBLIC include)
target_link_libraries(selfcharge_pipeline
  PUBLIC selfcharge_core selfcharge_io selfcharge_imaging selfcharge_fit selfcharge_turing
         selfcharge_dem selfcharge_analysis selfcharge_compare
  PRIVATE selfcharge_warnings)

# The shipped DEM map is found in the source tree when the program runs from its build tree.
set_source_files_properties(src/compare.cpp PROPERTIES COMPILE_DEFINITIONS "SELFCHARGE_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")

# selfcharge_sweep: the sweep job (parameter grids over the turing and dem
# jobs, MPI ranks and shards, the merged rate map). MPI is PRIVATE here and
# seen by src/sweep_mpi.cpp only; toml++ by src/sweep_config.cpp only.
find_package(MPI REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
add_library(selfcharge_sweep STATIC
  src/sweep.cpp src/sweep_config.cpp src/sweep_merge.cpp src/sweep_mpi.cpp)
target_include_directories(selfcharge_sweep PUBLIC include)
target_link_libraries(selfcharge_sweep
  PUBLIC selfcharge_pipeline
  PRIVATE selfcharge_compare MPI::MPI_C tomlplusplus::tomlplusplus selfcharge_warnings)
# The C API only: OpenMPI's deprecated C++ bindings would need libmpi_cxx.
set_source_files_properties(src/sweep_mpi.cpp PROPERTIES COMPILE_DEFINITIONS "OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
