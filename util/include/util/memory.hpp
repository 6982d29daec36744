#pragma once
#include <cstddef>
#include <string>

namespace quadrics::util {

// Peak resident set size of this process, in bytes (getrusage).
std::size_t peak_memory_bytes();

// Physical memory of the machine, in bytes (sysconf).
std::size_t physical_memory_bytes();

// What an input may ask for up front: 3/4 of physical memory, the rest left to the system and
// to what the estimate leaves out.
std::size_t memory_budget_bytes();

// "12.3 GiB": bytes for a message.
std::string format_bytes(double bytes);

// Throws quadrics::Error(where, ...) when `count` items of about `bytes_each` bytes exceed the
// memory budget, saying what they would need, what the machine has and how many would fit.
// `items` names them in the message ("samples", "instances").
void check_fits_in_memory(const std::string& where, double count, double bytes_each,
                          const std::string& items);

}  // namespace quadrics::util
