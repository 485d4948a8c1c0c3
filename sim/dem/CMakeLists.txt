# selfcharge_dem: the discrete-element model (paper Methods). It computes and
# hands out samples, frames and checkpoint state through observers (run.hpp);
# it writes no files, so it links core only. toml++ is used in config_toml.cpp
# only (PRIVATE).
find_package(tomlplusplus REQUIRED)
add_library(selfcharge_dem STATIC
  src/config.cpp src/config_toml.cpp src/simulation.cpp src/run.cpp
  src/charge.cpp src/field_kernels.cpp
  src/electrostatics/multipole.cpp src/electrostatics/geometry.cpp src/electrostatics/far_tree.cpp
  src/electrostatics/direct_sum.cpp src/electrostatics/term.cpp src/electrostatics/near_zone.cpp
  src/electrostatics/refresh.cpp src/electrostatics/scheduling.cpp src/electrostatics/charge_changes.cpp
  src/electrostatics/image_flips.cpp)
target_include_directories(selfcharge_dem PUBLIC include)
# sqrt without the errno branch (results are unchanged: IEEE sqrt either way).
target_compile_options(selfcharge_dem PRIVATE -fno-math-errno)
target_link_libraries(selfcharge_dem
  PUBLIC selfcharge_core
  PRIVATE OpenMP::OpenMP_CXX
  tomlplusplus::tomlplusplus selfcharge_warnings)
