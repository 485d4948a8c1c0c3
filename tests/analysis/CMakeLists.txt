# The analysis of DEM outputs (analysis/): observables on explicit small
# scenes against values computed by hand, spectra of known signals.
selfcharge_gtest(analysis_tests SOURCES observables_test.cpp touch_decomposition_test.cpp stop_rule_test.cpp coarse_series_test.cpp LIBS selfcharge_analysis)
