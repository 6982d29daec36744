#pragma once
// A small, fast PLY reader/writer shared by the point-cloud and the mesh readers.
//
// Reading is two steps: parse_ply_header() decodes the header, read_ply() walks the body once
// and copies the requested properties of the requested elements into float columns (scalars)
// and flat int64 arrays (one list property per element, e.g. face vertex_indices). Everything
// else is skipped. Binary bodies of fixed-size records are read column by column with memcpy
// (+ byte swap), so a 5M-point file costs little more than reading it from disk.
//
// Every error is a std::runtime_error whose message starts with the file name.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace quadrics::io {

// The whole contents of a file, read at once into a buffer backed by huge pages where the
// kernel allows (first-touch page faults dominate reading 100+ MB files otherwise).
class FileBytes {
 public:
  FileBytes() = default;
  FileBytes(FileBytes&& other) noexcept;
  FileBytes& operator=(FileBytes&& other) noexcept;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes();

  std::string_view view() const { return {data_, size_}; }
  std::size_t size() const { return size_; }

 private:
  friend FileBytes read_file_bytes(const std::filesystem::path& path);
  char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t mapped_ = 0;  // bytes of the anonymous mapping behind data_
};
// Throws std::runtime_error "PATH: cannot open: REASON" (missing, directory, unreadable).
FileBytes read_file_bytes(const std::filesystem::path& path);

// Asks the kernel to back [data, data + bytes) with transparent huge pages before it is first
// touched (a hint: no effect where unsupported). Large output arrays fill ~5x faster.
void prefer_huge_pages(const void* data, std::size_t bytes);
// reserve(n) plus the hint above; used before filling big columns.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  prefer_huge_pages(v.data(), n * sizeof(T));
}

namespace ply {

enum class Encoding { ascii, binary_little_endian, binary_big_endian };
enum class ScalarType : std::uint8_t {
  int8,
  uint8,
  int16,
  uint16,
  int32,
  uint32,
  float32,
  float64
};

std::size_t size_of(ScalarType type);
std::string_view name_of(ScalarType type);
bool is_integer(ScalarType type);

struct Property {
  std::string name;
  ScalarType type = ScalarType::float32;      // the item type for lists
  std::optional<ScalarType> list_count_type;  // set for list properties
  bool is_list() const { return list_count_type.has_value(); }
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  // Index of the first property called one of `names`, or -1.
  int find_property(std::span<const std::string_view> names) const;
};

struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  std::size_t body_offset = 0;  // first byte after "end_header\n"
  const Element* find_element(std::string_view name) const;
};

// Parses the header at the start of `bytes`. `name` (usually the file name) prefixes errors.
Header parse_ply_header(std::string_view bytes, const std::string& name);

// What a reader wants from one element. Each scalar is requested under alternative names
// (e.g. {"nx", "normal_x"}); at most one list property (e.g. {"vertex_indices",
// "vertex_index"}), whose item type must be an integer type.
struct ElementRequest {
  std::string element;
  std::vector<std::vector<std::string_view>> scalars;
  std::vector<std::string_view> list;
};

struct ElementData {
  bool present = false;  // the element exists in the file
  std::uint64_t count = 0;
  std::vector<bool> has_scalar;             // per requested scalar
  std::vector<std::vector<float>> scalars;  // per requested scalar: count values, or empty
  bool has_list = false;
  std::vector<std::uint64_t> list_offsets;  // count + 1 offsets into list_values
  std::vector<std::int64_t> list_values;
};

// Reads the body: one ElementData per request (an absent element gives present == false).
// Detects truncated bodies ("truncated binary body: vertex 1234 of 5000"), malformed ascii
// records and trailing data (a wrong element count). Memory is bounded by the input size,
// whatever counts the header declares.
std::vector<ElementData> read_ply(std::string_view bytes, const Header& header,
                                  std::span<const ElementRequest> requests,
                                  const std::string& name);

// Writes a binary little-endian PLY: a "vertex" element of float32 properties (one column of
// vertex_count values per name) and, when `faces` is non-empty, a "face" element with
// "list uchar int vertex_indices".
struct FloatColumn {
  std::string_view name;
  const float* values;
};
void write_binary_ply(const std::filesystem::path& path, std::span<const FloatColumn> columns,
                      std::size_t vertex_count,
                      std::span<const std::array<std::uint32_t, 3>> faces = {});

}  // namespace ply
}  // namespace quadrics::io
