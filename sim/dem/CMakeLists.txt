# selfcharge_dem: the discrete-element model (paper Methods). toml++ is used in
# config_toml.cpp only (PRIVATE); HDF5 goes through selfcharge_io.
find_package(tomlplusplus REQUIRED)
add_library(selfcharge_dem STATIC
  src/config.cpp src/config_toml.cpp src/simulation.cpp src/run.cpp
  src/charge.cpp src/electrostatics.cpp)
target_include_directories(selfcharge_dem PUBLIC include)
# sqrt without the errno branch (results are unchanged: IEEE sqrt either way).
target_compile_options(selfcharge_dem PRIVATE -fno-math-errno)
target_link_libraries(selfcharge_dem
  PUBLIC selfcharge_core selfcharge_io OpenMP::OpenMP_CXX
  PRIVATE tomlplusplus::tomlplusplus selfcharge_warnings)
