#pragma once
// f(i) for i in [0, n) on up to one thread per core, statically strided:
// each result depends on its i only, so the outcome is the same for any
// thread count. The first exception (in index order of the threads) is
// rethrown after all threads end.
#include <algorithm>
#include <exception>
#include <future>
#include <thread>
#include <vector>

namespace selfcharge::imaging::detail {

template <class F>
void parallel_for(int n, F&& f) {
  const int t = std::max(1, std::min(n, static_cast<int>(std::thread::hardware_concurrency())));
  auto stride = [&](int w) {
    for (int i = w; i < n; i += t) f(i);
  };
  std::vector<std::future<void>> rest;
  for (int w = 1; w < t; ++w) rest.push_back(std::async(std::launch::async, stride, w));
  std::exception_ptr err;
  try {
    stride(0);
  } catch (...) {
    err = std::current_exception();
  }
  for (auto& r : rest) try {
      r.get();
    } catch (...) {
      if (!err) err = std::current_exception();
    }
  if (err) std::rethrow_exception(err);
}

}  // namespace selfcharge::imaging::detail
