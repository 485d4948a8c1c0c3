# The selfcharge CLI. Every app/cmd_*.cpp registers one subcommand (all *.cpp here are built)
# (see command.hpp), so adding a command touches no shared file. Commands only
# map flags to the pipeline's Options; the pipeline does the work.
find_package(CLI11 REQUIRED)
file(GLOB SELFCHARGE_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(selfcharge ${SELFCHARGE_APP_SOURCES})
target_link_libraries(selfcharge PRIVATE CLI11::CLI11 selfcharge_pipeline selfcharge_sweep selfcharge_warnings)
