# The outputs opened by the tools physicists use: ParaView (pvbatch, its Xdmf3
# reader) for dem.xdmf, xarray (h5netcdf) for every HDF5 file, ImageJ for
# the superposition stack. The data
# come from the CLI itself (small runs, a few seconds).
if(TARGET selfcharge)
  set(_vdir ${CMAKE_CURRENT_BINARY_DIR}/out)
  set(_bin $<TARGET_FILE:selfcharge>)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dem_small.toml
    "[bed]\ngrains = 60\n[box]\nlx_m = 0.009\n[run]\nsettle_max_s = 0.01\nt_end_s = 0.01\n[output]\nsnapshot_interval_s = 0.004\n")
  # A charging bed above direct_max_grains: near_far and its error measurements.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dem_charged.toml
    "[bed]\ngrains = 80\n[box]\nlx_m = 0.009\n[run]\nsettle_max_s = 0.005\nt_end_s = 0.004\n[charging]\nchi_e = 1.0\neta = 1.0\n[output]\nsnapshot_interval_s = 0.002\n")
  add_test(NAME viewers_make_outputs
    COMMAND sh -c "rm -rf '${_vdir}' && mkdir -p '${_vdir}' && ${_bin} -q analyze '${CMAKE_SOURCE_DIR}/sample_data/drop_tower_synth.mp4' --out '${_vdir}/analyze' --px-per-mm 20 && ${_bin} -q turing --out '${_vdir}/turing' --nx 8 --ny 8 --nz 4 --t-end 2e4 --map --map-A 0:0.001:3 --map-AmB -0.001:0:3 && ${_bin} -q dem --config '${CMAKE_CURRENT_BINARY_DIR}/dem_small.toml' --out '${_vdir}/dem' && ${_bin} -q dem --config '${CMAKE_CURRENT_BINARY_DIR}/dem_charged.toml' --out '${_vdir}/dem_charged'")
  set_tests_properties(viewers_make_outputs PROPERTIES FIXTURES_SETUP viewer_outputs TIMEOUT 600)
  add_test(NAME viewers_paraview_reads_dem_xdmf
    COMMAND pvbatch --force-offscreen-rendering ${CMAKE_CURRENT_SOURCE_DIR}/check_paraview.py ${_vdir}/dem)
  add_test(NAME viewers_xarray_selects_by_coordinate
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_xarray.py ${_vdir}/analyze ${_vdir}/turing ${_vdir}/dem)
  add_test(NAME viewers_imagej_opens_the_superposition_stack
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_imagej.py ${_vdir}/analyze 20)
  set_tests_properties(viewers_paraview_reads_dem_xdmf viewers_xarray_selects_by_coordinate
                       viewers_imagej_opens_the_superposition_stack
    PROPERTIES FIXTURES_REQUIRED viewer_outputs TIMEOUT 300)
endif()
