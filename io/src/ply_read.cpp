#include <algorithm>
#include <bit>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "io/ply.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::io::ply {
namespace {

// ---- binary values --------------------------------------------------------------------------

template <std::size_t N>
struct UintOfSize;
template <>
struct UintOfSize<2> {
  using type = std::uint16_t;
};
template <>
struct UintOfSize<4> {
  using type = std::uint32_t;
};
template <>
struct UintOfSize<8> {
  using type = std::uint64_t;
};

inline std::uint16_t bswap(std::uint16_t v) { return __builtin_bswap16(v); }
inline std::uint32_t bswap(std::uint32_t v) { return __builtin_bswap32(v); }
inline std::uint64_t bswap(std::uint64_t v) { return __builtin_bswap64(v); }

template <class T, bool Swap>
T load(const char* p) {
  T value;
  if constexpr (sizeof(T) == 1 || !Swap) {
    std::memcpy(&value, p, sizeof value);
  } else {
    typename UintOfSize<sizeof(T)>::type bits;
    std::memcpy(&bits, p, sizeof bits);
    bits = bswap(bits);
    std::memcpy(&value, &bits, sizeof value);
  }
  return value;
}

template <class T>
float to_float(T v) {
  if constexpr (std::is_same_v<T, float>)
    return v;
  else if constexpr (std::is_same_v<T, double>)
    return util::narrow_to_float(v);
  else
    return static_cast<float>(v);
}

// The hot loop: one property of every fixed-size record, straight into its column.
template <class T, bool Swap>
void extract(const char* first, std::size_t stride, std::size_t n, float* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = to_float(load<T, Swap>(first + i * stride));
}

template <bool Swap>
void extract_column(ScalarType type, const char* first, std::size_t stride, std::size_t n,
                    float* out) {
  switch (type) {
    case ScalarType::int8:
      return extract<std::int8_t, Swap>(first, stride, n, out);
    case ScalarType::uint8:
      return extract<std::uint8_t, Swap>(first, stride, n, out);
    case ScalarType::int16:
      return extract<std::int16_t, Swap>(first, stride, n, out);
    case ScalarType::uint16:
      return extract<std::uint16_t, Swap>(first, stride, n, out);
    case ScalarType::int32:
      return extract<std::int32_t, Swap>(first, stride, n, out);
    case ScalarType::uint32:
      return extract<std::uint32_t, Swap>(first, stride, n, out);
    case ScalarType::float32:
      return extract<float, Swap>(first, stride, n, out);
    case ScalarType::float64:
      return extract<double, Swap>(first, stride, n, out);
  }
}

template <bool Swap>
float load_float(ScalarType type, const char* p) {
  switch (type) {
    case ScalarType::int8:
      return to_float(load<std::int8_t, Swap>(p));
    case ScalarType::uint8:
      return to_float(load<std::uint8_t, Swap>(p));
    case ScalarType::int16:
      return to_float(load<std::int16_t, Swap>(p));
    case ScalarType::uint16:
      return to_float(load<std::uint16_t, Swap>(p));
    case ScalarType::int32:
      return to_float(load<std::int32_t, Swap>(p));
    case ScalarType::uint32:
      return to_float(load<std::uint32_t, Swap>(p));
    case ScalarType::float32:
      return load<float, Swap>(p);
    case ScalarType::float64:
      return to_float(load<double, Swap>(p));
  }
  return 0;
}

// Integer types only (checked when the plan is made).
template <bool Swap>
std::int64_t load_integer(ScalarType type, const char* p) {
  switch (type) {
    case ScalarType::int8:
      return load<std::int8_t, Swap>(p);
    case ScalarType::uint8:
      return load<std::uint8_t, Swap>(p);
    case ScalarType::int16:
      return load<std::int16_t, Swap>(p);
    case ScalarType::uint16:
      return load<std::uint16_t, Swap>(p);
    case ScalarType::int32:
      return load<std::int32_t, Swap>(p);
    case ScalarType::uint32:
      return load<std::uint32_t, Swap>(p);
    case ScalarType::float32:
    case ScalarType::float64:
      break;
  }
  return 0;
}

// ---- ascii values ---------------------------------------------------------------------------

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// Tokens of one line.
class LineTokens {
 public:
  explicit LineTokens(std::string_view line) : line_(line) {}
  bool next(std::string_view& token) {
    while (pos_ < line_.size() && is_space(line_[pos_])) ++pos_;
    if (pos_ >= line_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !is_space(line_[pos_])) ++pos_;
    token = line_.substr(start, pos_ - start);
    return true;
  }

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

template <class T>
bool parse_number(std::string_view token, T& value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;  // from_chars rejects a leading '+'
  const auto [end, ec] = std::from_chars(first, last, value);
  return ec == std::errc{} && end == last;
}

// ---- the body walker ------------------------------------------------------------------------

struct Target {
  enum Kind { skip, scalar, list } kind = skip;
  std::size_t slot = 0;
};

class BodyReader {
 public:
  BodyReader(std::string_view bytes, const Header& header, const std::string& name)
      : bytes_(bytes), header_(header), name_(name), pos_(header.body_offset) {
    line_number_ = 1 + static_cast<std::size_t>(
                           std::count(bytes.begin(), bytes.begin() + header.body_offset, '\n'));
  }

  void read(const Element& element, const std::vector<Target>& targets, ElementData* out) {
    switch (header_.encoding) {
      case Encoding::ascii:
        return read_ascii(element, targets, out);
      case Encoding::binary_little_endian:
        return std::endian::native == std::endian::little
                   ? read_binary<false>(element, targets, out)
                   : read_binary<true>(element, targets, out);
      case Encoding::binary_big_endian:
        return std::endian::native == std::endian::big ? read_binary<false>(element, targets, out)
                                                       : read_binary<true>(element, targets, out);
    }
  }

  // Anything but whitespace after the last element means the header's counts are wrong.
  void check_trailing() {
    const bool ascii = header_.encoding == Encoding::ascii;
    std::size_t extra = 0;
    for (std::size_t i = pos_; i < bytes_.size(); ++i)
      if (!is_space(bytes_[i])) ++extra;
    if (extra == 0) return;
    if (ascii) {
      std::string_view line;
      next_line(line);
      fail("unexpected data after the last element on line " +
           std::to_string(line_number_reported_) + " (element count in the header too small?)");
    }
    fail(std::to_string(bytes_.size() - pos_) +
         " bytes of trailing data after the last element (element count in the header too "
         "small?)");
  }

 private:
  std::size_t remaining() const { return bytes_.size() - pos_; }

  // ---- binary
  template <bool Swap>
  void read_binary(const Element& element, const std::vector<Target>& targets, ElementData* out) {
    const bool fixed = std::none_of(element.properties.begin(), element.properties.end(),
                                    [](const Property& p) { return p.is_list(); });
    if (fixed) return read_binary_fixed<Swap>(element, targets, out);
    read_binary_records<Swap>(element, targets, out);
  }

  template <bool Swap>
  void read_binary_fixed(const Element& element, const std::vector<Target>& targets,
                         ElementData* out) {
    std::size_t record = 0;
    for (const Property& p : element.properties) record += size_of(p.type);
    if (record == 0) return;  // no properties: nothing to read, whatever the count
    if (element.count > remaining() / record) truncated(element, remaining() / record, "binary");
    const std::size_t n = static_cast<std::size_t>(element.count);
    std::size_t offset = 0;
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const Property& p = element.properties[k];
      if (targets[k].kind == Target::scalar) {
        std::vector<float>& column = out->scalars[targets[k].slot];
        reserve_huge(column, n);
        column.resize(n);
        extract_column<Swap>(p.type, bytes_.data() + pos_ + offset, record, n, column.data());
      }
      offset += size_of(p.type);
    }
    pos_ += n * record;
  }

  // Records with list properties have variable sizes: walk them one by one.
  template <bool Swap>
  void read_binary_records(const Element& element, const std::vector<Target>& targets,
                           ElementData* out) {
    std::size_t min_record = 0;
    for (const Property& p : element.properties)
      min_record += p.is_list() ? size_of(*p.list_count_type) : size_of(p.type);
    reserve(element, targets, out, remaining() / min_record + 1);
    for (std::uint64_t i = 0; i < element.count; ++i) {
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const Property& p = element.properties[k];
        if (!p.is_list()) {
          const std::size_t size = size_of(p.type);
          if (remaining() < size) truncated(element, i, "binary");
          if (targets[k].kind == Target::scalar)
            out->scalars[targets[k].slot].push_back(load_float<Swap>(p.type, bytes_.data() + pos_));
          pos_ += size;
          continue;
        }
        const std::size_t count_size = size_of(*p.list_count_type);
        if (remaining() < count_size) truncated(element, i, "binary");
        const std::int64_t n = load_integer<Swap>(*p.list_count_type, bytes_.data() + pos_);
        pos_ += count_size;
        if (n < 0) record_error(element, i, "negative list length " + std::to_string(n));
        const std::size_t item_size = size_of(p.type);
        const std::uint64_t bytes = static_cast<std::uint64_t>(n) * item_size;  // n < 2^32
        if (remaining() < bytes) truncated(element, i, "binary");
        if (targets[k].kind == Target::list) {
          for (std::int64_t j = 0; j < n; ++j)
            out->list_values.push_back(load_integer<Swap>(
                p.type, bytes_.data() + pos_ + static_cast<std::size_t>(j) * item_size));
          out->list_offsets.push_back(out->list_values.size());
        }
        pos_ += static_cast<std::size_t>(bytes);
      }
    }
  }

  // ---- ascii
  void read_ascii(const Element& element, const std::vector<Target>& targets, ElementData* out) {
    if (element.properties.empty()) return;
    // A record has at least one token per property, each a character plus a separator: this
    // bounds what we reserve by what the file can hold.
    reserve(element, targets, out, remaining() / (2 * element.properties.size() - 1) + 1);
    std::string_view line;
    for (std::uint64_t i = 0; i < element.count; ++i) {
      if (!next_line(line)) truncated(element, i, "ascii");
      LineTokens tokens(line);
      std::string_view token;
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const Property& p = element.properties[k];
        if (!tokens.next(token)) too_few_values(element, i);
        if (!p.is_list()) {
          if (targets[k].kind == Target::scalar) {
            double value = 0;
            if (!parse_number(token, value)) bad_value(element, i, token);
            out->scalars[targets[k].slot].push_back(util::narrow_to_float(value));
          }
          continue;
        }
        std::uint64_t n = 0;
        if (!parse_number(token, n)) bad_value(element, i, token);
        for (std::uint64_t j = 0; j < n; ++j) {
          if (!tokens.next(token)) too_few_values(element, i);
          if (targets[k].kind != Target::list) continue;
          std::int64_t value = 0;
          if (!parse_number(token, value)) bad_value(element, i, token);
          out->list_values.push_back(value);
        }
        if (targets[k].kind == Target::list) out->list_offsets.push_back(out->list_values.size());
      }
      if (tokens.next(token))
        record_error(element, i,
                     "too many values on line " + std::to_string(line_number_reported_));
    }
  }

  // Next non-blank line; false at the end of the input.
  bool next_line(std::string_view& line) {
    while (pos_ < bytes_.size()) {
      const char* start = bytes_.data() + pos_;
      const void* nl = std::memchr(start, '\n', remaining());
      const std::size_t length =
          nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - start) : remaining();
      line = std::string_view(start, length);
      pos_ += nl ? length + 1 : length;
      const std::size_t number = line_number_++;
      if (std::any_of(line.begin(), line.end(), [](char c) { return !is_space(c); })) {
        line_number_reported_ = number;
        return true;
      }
    }
    return false;
  }

  void reserve(const Element& element, const std::vector<Target>& targets, ElementData* out,
               std::size_t bound) const {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(element.count, bound));
    for (std::size_t k = 0; k < targets.size(); ++k) {
      if (targets[k].kind == Target::scalar) reserve_huge(out->scalars[targets[k].slot], n);
      if (targets[k].kind == Target::list) {
        reserve_huge(out->list_offsets, n + 1);
        reserve_huge(out->list_values, 3 * n);
      }
    }
  }

  [[noreturn]] void truncated(const Element& element, std::uint64_t index, const char* kind) const {
    fail(std::string("truncated ") + kind + " body: " + element.name + " " + std::to_string(index) +
         " of " + std::to_string(element.count));
  }
  [[noreturn]] void too_few_values(const Element& element, std::uint64_t index) const {
    record_error(element, index, "too few values on line " + std::to_string(line_number_reported_));
  }
  [[noreturn]] void bad_value(const Element& element, std::uint64_t index,
                              std::string_view token) const {
    const std::string shown(token.substr(0, 40));
    record_error(element, index,
                 "bad value '" + shown + "' on line " + std::to_string(line_number_reported_));
  }
  [[noreturn]] void record_error(const Element& element, std::uint64_t index,
                                 const std::string& what) const {
    fail(element.name + " " + std::to_string(index) + " of " + std::to_string(element.count) +
         ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { quadrics::fail(name_, what); }

  std::string_view bytes_;
  const Header& header_;
  const std::string& name_;
  std::size_t pos_;
  std::size_t line_number_ = 1;           // of the next line to read
  std::size_t line_number_reported_ = 0;  // of the current ascii record
};

// Which property of `element` feeds which requested slot; validates kinds and types.
std::vector<Target> plan(const Element& element, const ElementRequest& request, ElementData* out,
                         const std::string& name) {
  std::vector<Target> targets(element.properties.size());
  out->has_scalar.assign(request.scalars.size(), false);
  out->scalars.assign(request.scalars.size(), {});
  for (std::size_t s = 0; s < request.scalars.size(); ++s) {
    const int k = element.find_property(request.scalars[s]);
    if (k < 0) continue;
    const Property& p = element.properties[static_cast<std::size_t>(k)];
    if (p.is_list())
      quadrics::fail(name, "property '" + p.name + "' of element '" + element.name +
                               "' is a list, expected a scalar");
    if (targets[static_cast<std::size_t>(k)].kind != Target::skip)
      quadrics::fail(name, "property '" + p.name + "' requested twice");
    targets[static_cast<std::size_t>(k)] = {Target::scalar, s};
    out->has_scalar[s] = true;
  }
  if (!request.list.empty()) {
    const int k = element.find_property(request.list);
    if (k >= 0) {
      const Property& p = element.properties[static_cast<std::size_t>(k)];
      if (!p.is_list())
        quadrics::fail(name,
                       "property '" + p.name + "' of element '" + element.name + "' is not a list");
      if (!is_integer(p.type))
        quadrics::fail(name, "list '" + p.name + "' has non-integer item type '" +
                                 std::string(name_of(p.type)) + "'");
      targets[static_cast<std::size_t>(k)] = {Target::list, 0};
      out->has_list = true;
      out->list_offsets.push_back(0);
    }
  }
  return targets;
}

}  // namespace

std::vector<ElementData> read_ply(std::string_view bytes, const Header& header,
                                  std::span<const ElementRequest> requests,
                                  const std::string& name) {
  std::vector<ElementData> results(requests.size());
  BodyReader reader(bytes, header, name);
  for (const Element& element : header.elements) {
    ElementData* out = nullptr;
    const ElementRequest* request = nullptr;
    for (std::size_t r = 0; r < requests.size(); ++r)
      if (requests[r].element == element.name && !results[r].present) {
        out = &results[r];
        request = &requests[r];
        break;
      }
    ElementData ignored;
    if (!out) out = &ignored;
    const std::vector<Target> targets = request ? plan(element, *request, out, name)
                                                : std::vector<Target>(element.properties.size());
    out->present = true;
    out->count = element.count;
    reader.read(element, targets, out);
  }
  reader.check_trailing();
  return results;
}

}  // namespace quadrics::io::ply
