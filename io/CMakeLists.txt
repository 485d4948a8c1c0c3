# selfcharge_io: HDF5 (private), CSV, JSON (nlohmann), gnuplot PNGs.
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(nlohmann_json REQUIRED)
add_library(selfcharge_io STATIC src/h5.cpp src/table.cpp src/json.cpp src/plot.cpp)
target_include_directories(selfcharge_io PUBLIC include)
target_include_directories(selfcharge_io SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(selfcharge_io PUBLIC selfcharge_core nlohmann_json::nlohmann_json
                                    PRIVATE ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES} selfcharge_warnings)
target_compile_definitions(selfcharge_io PRIVATE ${HDF5_DEFINITIONS})
