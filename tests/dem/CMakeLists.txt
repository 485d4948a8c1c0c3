selfcharge_gtest(dem_tests
  SOURCES contact_test.cpp bed_test.cpp config_test.cpp charge_force_purity_test.cpp
    electrostatics_test.cpp charge_model_test.cpp kick_test.cpp kick_lasting_test.cpp
    field_kernels_test.cpp energy_series_test.cpp first_touch_rule_test.cpp
  LIBS selfcharge_dem selfcharge_io selfcharge_core)
# field_kernels_test.cpp tests the module's internal SIMD kernels directly.
target_include_directories(dem_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/dem/src)

# SIGINT/SIGTERM: stop within a second, keep the checkpoint, resume bit-identically.
if(TARGET selfcharge)
  add_test(NAME DemCli.InterruptKeepsTheCheckpointAndResumesBitIdentically
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.py)
  set_tests_properties(DemCli.InterruptKeepsTheCheckpointAndResumesBitIdentically PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>" TIMEOUT 600)
endif()

# scripts/plot_fig2a.py: the paper's Fig. 2a overlay from two tiny charging runs.
if(TARGET selfcharge)
  add_test(NAME DemCli.Fig2aOverlayDrawsEveryRunWithItsFit
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fig2a_test.py)
  set_tests_properties(DemCli.Fig2aOverlayDrawsEveryRunWithItsFit PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>;FIG2A_SCRIPT=${PROJECT_SOURCE_DIR}/scripts/plot_fig2a.py"
    TIMEOUT 600)
endif()

# A checkpoint from before the first-touch gap was recorded resumes only under that gap.
if(TARGET selfcharge)
  add_test(NAME DemCli.OldCheckpointResumesOnlyUnderTheGapItRanWith
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_defaults_test.py)
  set_tests_properties(DemCli.OldCheckpointResumesOnlyUnderTheGapItRanWith PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>" TIMEOUT 600)
endif()

# scripts/plot_fig2.py: Fig. 2a-c from a hand-made DEM rate map.
add_test(NAME DemCli.Fig2FromAMapDrawsItsSeriesAndRates COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fig2_test.py)
set_tests_properties(DemCli.Fig2FromAMapDrawsItsSeriesAndRates PROPERTIES
  ENVIRONMENT "FIG2_SCRIPT=${PROJECT_SOURCE_DIR}/scripts/plot_fig2.py" TIMEOUT 120)

# A run stopped by the overlap guard keeps its checkpoint; a resume with a
# wider guard ends bit-identical to a run that had it from the start.
if(TARGET selfcharge)
  add_test(NAME DemCli.FailedRunKeepsItsCheckpointAndResumesWithAWiderGuard
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/failed_run_test.py)
  set_tests_properties(DemCli.FailedRunKeepsItsCheckpointAndResumesWithAWiderGuard PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>" TIMEOUT 600)
endif()

# scripts/plot_breathing.py: q̄ and Δz over a window, on synthetic runs with known phases.
add_test(NAME DemScripts.BreathingPlotReportsTheCorrelationOfKnownSeries
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/breathing_plot_test.py)
set_tests_properties(DemScripts.BreathingPlotReportsTheCorrelationOfKnownSeries PROPERTIES
  ENVIRONMENT "BREATHING_SCRIPT=${PROJECT_SOURCE_DIR}/scripts/plot_breathing.py" TIMEOUT 120)

# scripts/paper_reference.py: the paper's statements beside runs with known answers.
add_test(NAME DemScripts.PaperReferenceMeasuresKnownRunsAndSaysWhatIsNotMeasured
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/paper_reference_test.py)
set_tests_properties(DemScripts.PaperReferenceMeasuresKnownRunsAndSaysWhatIsNotMeasured PROPERTIES
  ENVIRONMENT "PAPER_REFERENCE_SCRIPT=${PROJECT_SOURCE_DIR}/scripts/paper_reference.py" TIMEOUT 120)

# [run] stop_when = "rate_known": a real run ends itself, says why, and resumes to the same stop.
if(TARGET selfcharge)
  add_test(NAME DemCli.RateKnownRunStopsItselfAndResumesToTheSameStop
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/stop_rule_cli_test.py)
  set_tests_properties(DemCli.RateKnownRunStopsItselfAndResumesToTheSameStop PROPERTIES
    ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>" TIMEOUT 600)
endif()
