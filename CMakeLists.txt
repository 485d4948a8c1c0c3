cmake_minimum_required(VERSION 3.25)
project(selfcharge VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SELFCHARGE_WERROR "Treat warnings as errors" OFF)
option(SELFCHARGE_SANITIZE "Build with ASan+UBSan" OFF)
option(SELFCHARGE_BUILD_BENCH "Build Google Benchmark executables" ON)
option(SELFCHARGE_FUZZ "Build the libFuzzer targets in fuzz/ (clang; ASan+UBSan)" OFF)
option(SELFCHARGE_PYTHON "Build the Python module (python/, pybind11)" ON)
# The Python module links the static libraries into a shared object, which
# needs position-independent code in every one of them.
if(SELFCHARGE_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings as an INTERFACE target linked PRIVATE by every module (CLI11/fmt style).
add_library(selfcharge_warnings INTERFACE)
target_compile_options(selfcharge_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  # GCC 12 reports false -Wrestrict positives inside libstdc++ string concatenation
  # at -O3 (GCC bug 105329); they are not in our code.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  $<$<BOOL:${SELFCHARGE_WERROR}>:-Werror>)
if(SELFCHARGE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SELFCHARGE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SELFCHARGE_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  # Every library gets coverage instrumentation and the sanitizers; only the
  # fuzz_<target> executables link libFuzzer's main (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED)

# Modules, bottom-up. Each is one static library with a narrow public header
# in <module>/include/selfcharge/<module>/ and its dependencies PRIVATE.
foreach(module core io imaging fit sim/turing sim/dem analysis compare pipeline app)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(SELFCHARGE_PYTHON)
  add_subdirectory(python)  # `import selfcharge` (docs/python.md)
endif()

enable_testing()
find_package(GTest REQUIRED)
include(GoogleTest)
add_subdirectory(tests)
add_subdirectory(fuzz)  # harnesses and their regression test always; fuzzers with SELFCHARGE_FUZZ
if(SELFCHARGE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
  add_subdirectory(studies)
endif()

# ---------------------------------------------------------------- install
# `cmake --install build [--prefix P]`: the CLI in P/bin, documentation in
# P/share/doc/selfcharge, sample configs and the sample video in
# P/share/selfcharge/sample_data. `cpack -G DEB` (in build/) makes a .deb
# whose dependencies dpkg-shlibdeps reads off the binary: the Debian runtime
# packages of OpenCV, Ceres, HDF5, FFTW, … (plus gnuplot and ffmpeg, which
# are run as programs).
include(GNUInstallDirs)
install(TARGETS selfcharge RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES README.md ARCHITECTURE.md LICENSE CITATION.cff DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(DIRECTORY sample_data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/selfcharge/sample_data)

set(CPACK_PACKAGE_NAME selfcharge)
set(CPACK_PACKAGE_VENDOR "selfcharge developers")
set(CPACK_PACKAGE_CONTACT "selfcharge developers <selfcharge@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "drop-tower videos of vibrated grains -> bed-height decay rate, compared with DEM and Turing charging models")
set(CPACK_RESOURCE_FILE_LICENSE ${CMAKE_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGE_INSTALL_DIRECTORY selfcharge)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "gnuplot-nox | gnuplot, ffmpeg")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-numpy, python3-xarray")  # the Python module
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
