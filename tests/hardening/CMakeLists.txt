# Hardening: bad inputs, signals and kills through the binary (docs/hardening.md
# lists every row and the test that checks it). Python with h5py, as tests/cli.
if(TARGET selfcharge)
  set(PY /usr/bin/python3)
  set(DIR ${CMAKE_CURRENT_SOURCE_DIR})
  set(groups
    "analyze_inputs|analyze_inputs.py"
    "outputs|outputs.py"
    "fit_csv|fit_csv.py"
    "configs|configs.py"
    "signals_analyze|signals.py|analyze"
    "signals_sweep_turing|signals.py|sweep_turing"
    "signals_sweep_dem|signals.py|sweep_dem"
    "kill9_dem|kill9.py|dem"
    "kill9_sweep|kill9.py|sweep")
  foreach(g ${groups})
    string(REPLACE "|" ";" parts "${g}")
    list(GET parts 0 name)
    list(GET parts 1 script)
    set(args "")
    list(LENGTH parts n)
    if(n GREATER 2)
      list(GET parts 2 args)
    endif()
    add_test(NAME hardening_${name} COMMAND ${PY} ${DIR}/${script} ${args} WORKING_DIRECTORY ${DIR})
    set_tests_properties(hardening_${name} PROPERTIES
      ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>;PYTHONDONTWRITEBYTECODE=1" TIMEOUT 600)
  endforeach()
endif()
