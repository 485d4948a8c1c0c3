# selfcharge_core: errors, progress, atomic output files, physical constants.
# No third-party dependencies, so every module may link it.
add_library(selfcharge_core STATIC src/error.cpp src/progress.cpp src/atomic_file.cpp src/output_dir.cpp src/text.cpp src/interrupt.cpp)
target_include_directories(selfcharge_core PUBLIC include)
target_link_libraries(selfcharge_core PRIVATE selfcharge_warnings)
set_source_files_properties(src/error.cpp PROPERTIES COMPILE_DEFINITIONS "SELFCHARGE_VERSION=\"${PROJECT_VERSION}\"")
# The git revision at build time (every build checks HEAD; a new commit
# rebuilds one generated file): cmake/git_revision.cmake.
set(SELFCHARGE_REV_CPP ${CMAKE_BINARY_DIR}/generated/git_revision.cpp)
add_custom_target(selfcharge_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${SELFCHARGE_REV_CPP}
          -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${SELFCHARGE_REV_CPP}
  COMMENT "git revision")
target_sources(selfcharge_core PRIVATE ${SELFCHARGE_REV_CPP})
add_dependencies(selfcharge_core selfcharge_git_revision)
