# sim/turing tests. The dense-expm oracle uses Eigen's unsupported
# MatrixFunctions (libeigen3-dev), header-only, in long double.
find_package(Eigen3 REQUIRED NO_MODULE)
selfcharge_gtest(turing_tests
  SOURCES exact_solver_test.cpp euler_test.cpp dispersion_test.cpp transient_test.cpp
          validation_test.cpp
  LIBS selfcharge_turing Eigen3::Eigen)
