# selfcharge_analysis: what a DEM run's outputs mean (paper Eq. 3, Figs. 2-4):
# frame observables by height, R_cg, polarisation, spectra, breathing, the
# growth rate of log10 q_bar and the bed by height, as typed results. No
# files, no JSON: pipeline/ writes them; bench/, studies/ and tests/ use the
# same public headers.
add_library(selfcharge_analysis STATIC
  src/charge_observables.cpp src/spectrum.cpp src/bed_frame.cpp src/charging.cpp src/stop_rule.cpp)
target_include_directories(selfcharge_analysis PUBLIC include)
target_link_libraries(selfcharge_analysis
  PUBLIC selfcharge_core selfcharge_dem selfcharge_fit
  PRIVATE selfcharge_warnings)
