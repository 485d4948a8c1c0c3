# selfcharge_turing: the paper's linear reaction–diffusion model (Eq. 4):
# Euler finite differences, the exact FFT/DCT spectral solver, dispersion,
# the non-normal transient and rate maps. FFTW stays private to this module.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
add_library(selfcharge_turing STATIC
  src/model.cpp src/dispersion.cpp src/solvers.cpp src/transient.cpp src/rate_map.cpp
  src/pattern.cpp)
target_include_directories(selfcharge_turing PUBLIC include)
target_link_libraries(selfcharge_turing PUBLIC selfcharge_core
                                        PRIVATE PkgConfig::FFTW3 selfcharge_warnings)
