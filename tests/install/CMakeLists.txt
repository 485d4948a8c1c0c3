# Installs like a C++ tool: `cmake --install` into a temporary prefix and the
# .deb from CPack, each run from where it landed.
if(TARGET selfcharge)
  set(_idir ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME install_into_a_prefix_runs_from_there
    COMMAND sh -c "rm -rf '${_idir}/prefix' && ${CMAKE_COMMAND} --install '${CMAKE_BINARY_DIR}' --prefix '${_idir}/prefix' >/dev/null && '${_idir}/prefix/bin/selfcharge' --version | grep -q '^selfcharge ' && test -f '${_idir}/prefix/share/doc/selfcharge/LICENSE' && test -f '${_idir}/prefix/share/selfcharge/sample_data/dem_bed.toml' && test -f '${_idir}/prefix/share/doc/selfcharge/docs/dem.md'")
  add_test(NAME deb_package_depends_on_debian_runtime_packages
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_deb.sh ${CMAKE_BINARY_DIR} ${_idir}/deb)
  set_tests_properties(install_into_a_prefix_runs_from_there deb_package_depends_on_debian_runtime_packages
    PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
endif()
