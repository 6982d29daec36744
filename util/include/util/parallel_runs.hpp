#pragma once
// A parallel loop over [0, count) on std::threads, for work whose items differ widely in cost:
// runs of `run` consecutive indices are handed out in order by an atomic counter. fn(i) must
// write only its own item's results, so they are the same for any split and thread count.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace quadrics::util {

// Calls fn(i) for every i in [0, count), on at most hardware_concurrency threads (one when the
// work is under four runs). The first exception thrown stops the other threads from taking
// new runs and is rethrown here.
template <class Fn>
void parallel_runs(std::size_t count, std::size_t run, Fn fn) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    try {
      for (std::size_t begin; !failed && (begin = next.fetch_add(run)) < count;)
        for (std::size_t i = begin; i < std::min(begin + run, count); ++i) fn(i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  const std::size_t threads = std::clamp<std::size_t>(
      count / (4 * run), 1, std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> workers;
  for (std::size_t t = 1; t < threads; ++t) workers.emplace_back(work);
  work();
  for (std::thread& w : workers) w.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace quadrics::util
