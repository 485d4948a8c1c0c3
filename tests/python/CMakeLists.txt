# The Python module's tests (pytest, Debian's /usr/bin/python3 with numpy,
# xarray, h5py, pytest from scripts/setup-deps.sh) against the build tree's
# package (build/python) and the CLI beside it (docs/python.md).
if(TARGET _selfcharge)
  set(_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "SELFCHARGE_BIN=${CMAKE_BINARY_DIR}/bin/selfcharge"
           "SELFCHARGE_SOURCE=${CMAKE_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1")
  foreach(suite bindings examples)
    add_test(NAME python_${suite}
      COMMAND ${SELFCHARGE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/test_${suite}.py --rootdir ${CMAKE_CURRENT_SOURCE_DIR}
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(python_${suite} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 600)
  endforeach()
  # `cmake --install` puts the package beside the CLI; it imports from there.
  set(_p ${CMAKE_CURRENT_BINARY_DIR}/prefix)
  add_test(NAME python_module_installs_beside_the_cli
    COMMAND sh -c "rm -rf '${_p}' && ${CMAKE_COMMAND} --install '${CMAKE_BINARY_DIR}' --prefix '${_p}' >/dev/null && test -x '${_p}/bin/selfcharge' && cd / && PYTHONPATH='${_p}/${SELFCHARGE_PYTHON_INSTALL_DIR}' ${SELFCHARGE_PYTHON_EXECUTABLE} -c 'import selfcharge, sys; assert selfcharge.__file__.startswith(sys.argv[1]), selfcharge.__file__; print(selfcharge.fit([0, 1, 2, 3, 4], [5, 3.2, 2.1, 1.6, 1.3]).a)' '${_p}'")
  set_tests_properties(python_module_installs_beside_the_cli PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
endif()
