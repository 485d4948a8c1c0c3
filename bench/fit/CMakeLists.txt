# fit_benchmark: speed against error for naive LM, VarPro + Ceres LM,
# VarPro + Gauss-Newton and (when /usr/bin/python3 has scipy) curve_fit.
find_package(Ceres REQUIRED)
add_executable(fit_benchmark fit_benchmark.cpp)
target_include_directories(fit_benchmark PRIVATE ${CMAKE_SOURCE_DIR}/tests/fit)
target_link_libraries(fit_benchmark PRIVATE selfcharge_fit Ceres::ceres benchmark::benchmark
  selfcharge_warnings)
target_compile_definitions(fit_benchmark PRIVATE
  SELFCHARGE_SCIPY_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/scipy_curve_fit.py")
