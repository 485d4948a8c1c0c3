# selfcharge_fit: exponential-decay fit (Ceres, private) and growth-rate fit.
find_package(Ceres REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
file(GLOB FIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(selfcharge_fit STATIC ${FIT_SOURCES})
target_include_directories(selfcharge_fit PUBLIC include)
target_link_libraries(selfcharge_fit PUBLIC selfcharge_core PRIVATE Ceres::ceres Eigen3::Eigen selfcharge_warnings)
