# selfcharge_core: errors, progress, atomic output files, physical constants.
# No third-party dependencies, so every module may link it.
add_library(selfcharge_core STATIC src/error.cpp src/progress.cpp src/atomic_file.cpp src/output_dir.cpp src/text.cpp src/interrupt.cpp)
target_include_directories(selfcharge_core PUBLIC include)
target_link_libraries(selfcharge_core PRIVATE selfcharge_warnings)
# Only error.cpp sees the revision, so a new commit rebuilds one file.
set_source_files_properties(src/error.cpp PROPERTIES COMPILE_DEFINITIONS
  "SELFCHARGE_VERSION=\"${PROJECT_VERSION}\";SELFCHARGE_GIT_REV=\"${SELFCHARGE_GIT_REV}\"")
