# Outputs bit-identical across thread counts and across a stop and resume
# (determinism_test.py compares every HDF5 dataset with h5py).
if(TARGET selfcharge)
  foreach(case "dem;direct" "dem;near_far" "dem;near_far_inner" "dem;near_far_held" "turing")
    string(REPLACE ";" "_" name "${case}")
    add_test(NAME Determinism.${name}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/determinism_test.py ${case})
    set_tests_properties(Determinism.${name} PROPERTIES
      ENVIRONMENT "SELFCHARGE_BIN=$<TARGET_FILE:selfcharge>" TIMEOUT 600)
  endforeach()
endif()
