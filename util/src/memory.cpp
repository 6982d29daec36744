#include "util/memory.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "util/error.hpp"

namespace quadrics::util {

std::size_t peak_memory_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return std::size_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

std::size_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? std::size_t(pages) * std::size_t(page) : 0;
}

std::size_t memory_budget_bytes() { return physical_memory_bytes() / 4 * 3; }

std::string format_bytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  return text;
}

void check_fits_in_memory(const std::string& where, double count, double bytes_each,
                          const std::string& items) {
  const double budget = double(memory_budget_bytes());
  const double needed = count * bytes_each;
  if (!(budget > 0) || needed <= budget) return;
  char fit[32];
  std::snprintf(fit, sizeof fit, "%.0f", std::floor(budget / bytes_each));
  fail(where, std::to_string(static_cast<unsigned long long>(count)) + " " + items +
                  " need about " + format_bytes(needed) + ", more than the " +
                  format_bytes(budget) + " this machine can give (3/4 of its " +
                  format_bytes(double(physical_memory_bytes())) + "): at most " + fit + " fit");
}

}  // namespace quadrics::util
