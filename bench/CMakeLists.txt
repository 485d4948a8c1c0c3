# Google Benchmark executables (not run by ctest; `make bench` runs them).
foreach(b IN ITEMS analyze fit imaging turing dem)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${b}/CMakeLists.txt)
    add_subdirectory(${b})
  endif()
endforeach()
