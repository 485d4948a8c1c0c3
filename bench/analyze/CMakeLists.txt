find_package(OpenCV REQUIRED COMPONENTS core videoio)
add_executable(analyze_benchmark analyze_benchmark.cpp)
target_include_directories(analyze_benchmark SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(analyze_benchmark PRIVATE selfcharge_imaging ${OpenCV_LIBS} benchmark::benchmark selfcharge_warnings)
