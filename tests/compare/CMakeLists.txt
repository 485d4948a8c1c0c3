# compare and sweep: the library against hand-made references (GoogleTest),
# the commands end to end (Python with h5py: hand-made maps, synthetic
# measurements, serial vs mpirun maps, interrupted sweeps), and report.html
# rendered by headless Chromium.
selfcharge_gtest(compare_tests SOURCES compare_test.cpp calibrate_test.cpp LIBS selfcharge_compare selfcharge_sweep)
set(PY /usr/bin/python3)
set(SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/compare_cli_test.py)
foreach(group handmade_map bad_inputs calibrate_recovers_a_known_time_scale sweep_dem_eta_zero_needs_no_run sweep_dem_shares_one_settled_bed sweep_mpi_equals_serial sweep_rerun_completes_missing sweep_takes_committed_points compare_without_sim_uses_the_shipped_map report_in_chromium)
  add_test(NAME compare_${group} COMMAND ${PY} ${SCRIPT} ${group})
  set_tests_properties(compare_${group} PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=${CMAKE_BINARY_DIR}/bin/selfcharge;SELFCHARGE_SOURCE=${CMAKE_SOURCE_DIR}"
    TIMEOUT 600)
endforeach()
# docs/slurm_sweep.sh on a one-node Slurm the test starts (skipped, with its
# reason, only where Slurm cannot start: exit 77).
add_test(NAME compare_slurm_job_array_equals_serial COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.py)
set_tests_properties(compare_slurm_job_array_equals_serial PROPERTIES
  ENVIRONMENT "SELFCHARGE_BIN=${CMAKE_BINARY_DIR}/bin/selfcharge;SELFCHARGE_SOURCE=${CMAKE_SOURCE_DIR}"
  SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
