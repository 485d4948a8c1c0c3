// One libFuzzer target; SELFCHARGE_FUZZ_RUN names the harness function
// (fuzz/harness/harness.hpp). Rejected input is a normal outcome.
#include <cstdlib>

#include "harness.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // OpenCV refuses images above this many pixels (its default, 2^30, lets a
  // 30-byte PNG header ask for gigabytes, which reads as an out-of-memory
  // report rather than a finding in our code). Kept unless set by the caller.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "4194304", 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)selfcharge::fuzz::SELFCHARGE_FUZZ_RUN({data, size});
  return 0;
}
