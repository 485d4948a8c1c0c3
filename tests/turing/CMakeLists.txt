# sim/turing tests. The dense-expm oracle uses Eigen's unsupported
# MatrixFunctions (libeigen3-dev), header-only, in long double.
find_package(Eigen3 REQUIRED NO_MODULE)
selfcharge_gtest(turing_tests
  SOURCES exact_solver_test.cpp euler_test.cpp dispersion_test.cpp transient_test.cpp
          validation_test.cpp rate_map_test.cpp run_rate_test.cpp
  LIBS selfcharge_turing selfcharge_pipeline Eigen3::Eigen)

# The CLI's contract: exit 2 with one line for bad input, and the summary.json
# keys of docs/contract.md. Registered only where the selfcharge target exists.
if(TARGET selfcharge)
  set(_tdir ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
  add_test(NAME TuringCli.NegativeDiffusivityExitsWithCode2
    COMMAND sh -c "rm -rf '${_tdir}/neg'; $<TARGET_FILE:selfcharge> -q turing --out '${_tdir}/neg' --Dp -1 2>'${_tdir}.neg.err'; rc=$?; cat '${_tdir}.neg.err'; test $rc -eq 2 && grep -q 'selfcharge: error: --Dp must be >= 0' '${_tdir}.neg.err' && test ! -e '${_tdir}/neg/summary.json'")
  add_test(NAME TuringCli.UnstableEulerStepExitsWithCode2NamingTheLimit
    COMMAND sh -c "rm -rf '${_tdir}/unstable'; $<TARGET_FILE:selfcharge> -q turing --out '${_tdir}/unstable' --solver euler --A 2.25 --B 6.25 --dt 0.5 --nx 4 --ny 4 --nz 3 --dx 1 2>'${_tdir}.un.err'; rc=$?; cat '${_tdir}.un.err'; test $rc -eq 2 && grep -q 'stability limit 0.4999' '${_tdir}.un.err'")
  add_test(NAME TuringCli.ZeroSizeGridExitsWithCode2
    COMMAND sh -c "$<TARGET_FILE:selfcharge> -q turing --out '${_tdir}/zero' --nx 0 2>&1 | grep -q 'at least one cell'; test $? -eq 0 && { $<TARGET_FILE:selfcharge> -q turing --out '${_tdir}/zero' --nx 0 2>/dev/null; test $? -eq 2; }")
  add_test(NAME TuringCli.WritesTheContractSummary
    COMMAND sh -c "rm -rf '${_tdir}/ok' && $<TARGET_FILE:selfcharge> -q turing --out '${_tdir}/ok' --solver euler --nx 8 --ny 8 --nz 4 --t-end 2e4 --map --map-A 0:0.001:3 --map-AmB -0.001:0:3 && /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/check_cli_outputs.py' '${_tdir}/ok'")
endif()
