# The selfcharge CLI. Every app/cmd_*.cpp registers one subcommand (all *.cpp here are built)
# (see command.hpp), so adding a command touches no shared file.
find_package(CLI11 REQUIRED)
file(GLOB SELFCHARGE_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(selfcharge ${SELFCHARGE_APP_SOURCES})
target_link_libraries(selfcharge PRIVATE CLI11::CLI11 selfcharge_core selfcharge_io
  selfcharge_imaging selfcharge_fit selfcharge_warnings)
foreach(lib selfcharge_turing selfcharge_dem selfcharge_compare)
  if(TARGET ${lib})
    target_link_libraries(selfcharge PRIVATE ${lib})
  endif()
endforeach()
target_compile_definitions(selfcharge PRIVATE SELFCHARGE_VERSION="${PROJECT_VERSION}")
