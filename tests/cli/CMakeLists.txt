# End-to-end tests of the selfcharge CLI, driven by /usr/bin/python3 (Debian's
# python3 with h5py/numpy, installed by scripts/setup-deps.sh).
set(PY /usr/bin/python3)
set(SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py)
foreach(group recover_mjpg recover_png recover_tiff16 outputs bad_inputs)
  add_test(NAME cli_${group} COMMAND ${PY} ${SCRIPT} ${group})
  set_tests_properties(cli_${group} PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=${CMAKE_BINARY_DIR}/bin/selfcharge" TIMEOUT 600)
endforeach()
