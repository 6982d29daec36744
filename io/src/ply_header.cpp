#include <charconv>
#include <stdexcept>

#include "io/ply.hpp"
#include "util/error.hpp"

namespace quadrics::io::ply {
namespace {

struct TypeName {
  std::string_view name;
  ScalarType type;
};
// The classic names and their sized aliases.
constexpr TypeName kTypeNames[] = {
    {"char", ScalarType::int8},      {"int8", ScalarType::int8},
    {"uchar", ScalarType::uint8},    {"uint8", ScalarType::uint8},
    {"short", ScalarType::int16},    {"int16", ScalarType::int16},
    {"ushort", ScalarType::uint16},  {"uint16", ScalarType::uint16},
    {"int", ScalarType::int32},      {"int32", ScalarType::int32},
    {"uint", ScalarType::uint32},    {"uint32", ScalarType::uint32},
    {"float", ScalarType::float32},  {"float32", ScalarType::float32},
    {"double", ScalarType::float64}, {"float64", ScalarType::float64},
};

std::optional<ScalarType> parse_type(std::string_view word) {
  for (const TypeName& t : kTypeNames)
    if (t.name == word) return t.type;
  return std::nullopt;
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// Walks the header line by line; `line_number` is 1-based for messages.
class HeaderParser {
 public:
  HeaderParser(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  Header parse() {
    if (next_line() != "ply") fail("not a PLY file (missing 'ply' magic on the first line)");
    Header header;
    bool have_format = false;
    while (true) {
      const std::string_view line = next_line();
      const std::vector<std::string_view> words = split_words(line);
      if (words.empty()) continue;
      const std::string_view keyword = words[0];
      if (keyword == "end_header") break;
      if (keyword == "comment" || keyword == "obj_info") continue;
      if (keyword == "format") {
        header.encoding = parse_format(words);
        have_format = true;
      } else if (keyword == "element") {
        Element element = parse_element(words);
        if (header.find_element(element.name)) fail("duplicate element '" + element.name + "'");
        header.elements.push_back(std::move(element));
      } else if (keyword == "property") {
        if (header.elements.empty()) fail("property before any element");
        add_property(header.elements.back(), words);
      } else {
        fail("unknown header keyword '" + std::string(keyword) + "'");
      }
    }
    if (!have_format) fail("header has no format line");
    header.body_offset = pos_;
    return header;
  }

 private:
  std::string_view next_line() {
    if (pos_ >= bytes_.size()) fail("header not terminated by 'end_header'");
    const std::size_t eol = bytes_.find('\n', pos_);
    if (eol == std::string_view::npos) fail("header not terminated by 'end_header'");
    std::string_view line = bytes_.substr(pos_, eol - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = eol + 1;
    ++line_number_;
    return line;
  }

  Encoding parse_format(const std::vector<std::string_view>& words) const {
    if (words.size() != 3) fail("malformed format line");
    if (words[2] != "1.0" && words[2] != "1")
      fail("unsupported PLY version '" + std::string(words[2]) + "'");
    if (words[1] == "ascii") return Encoding::ascii;
    if (words[1] == "binary_little_endian") return Encoding::binary_little_endian;
    if (words[1] == "binary_big_endian") return Encoding::binary_big_endian;
    fail("unknown format '" + std::string(words[1]) + "'");
  }

  Element parse_element(const std::vector<std::string_view>& words) const {
    if (words.size() != 3) fail("malformed element line");
    Element element;
    element.name = std::string(words[1]);
    const std::string_view count = words[2];
    const auto [end, ec] =
        std::from_chars(count.data(), count.data() + count.size(), element.count);
    if (ec != std::errc{} || end != count.data() + count.size())
      fail("bad count '" + std::string(count) + "' for element '" + element.name + "'");
    return element;
  }

  void add_property(Element& element, const std::vector<std::string_view>& words) const {
    Property property;
    if (words.size() >= 2 && words[1] == "list") {
      if (words.size() != 5) fail("malformed list property line");
      property.name = std::string(words[4]);
      const std::optional<ScalarType> count_type = parse_type(words[2]);
      if (!count_type) unsupported(words[2], property.name);
      if (!is_integer(*count_type))
        fail("list count type '" + std::string(words[2]) + "' of '" + property.name +
             "' is not an integer type");
      property.list_count_type = count_type;
      const std::optional<ScalarType> item_type = parse_type(words[3]);
      if (!item_type) unsupported(words[3], property.name);
      property.type = *item_type;
    } else {
      if (words.size() != 3) fail("malformed property line");
      property.name = std::string(words[2]);
      const std::optional<ScalarType> type = parse_type(words[1]);
      if (!type) unsupported(words[1], property.name);
      property.type = *type;
    }
    // Readers take the first property of a name: a second one would be silently ignored.
    for (const Property& p : element.properties)
      if (p.name == property.name)
        fail("duplicate property '" + property.name + "' in element '" + element.name + "'");
    element.properties.push_back(std::move(property));
  }

  [[noreturn]] void unsupported(std::string_view type, const std::string& property) const {
    fail("unsupported property type '" + std::string(type) + "' for '" + property + "'");
  }

  [[noreturn]] void fail(const std::string& what) const {
    quadrics::fail(name_, "PLY header line " + std::to_string(line_number_) + ": " + what);
  }

  std::string_view bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_number_ = 0;
};

}  // namespace

std::size_t size_of(ScalarType type) {
  switch (type) {
    case ScalarType::int8:
    case ScalarType::uint8:
      return 1;
    case ScalarType::int16:
    case ScalarType::uint16:
      return 2;
    case ScalarType::int32:
    case ScalarType::uint32:
    case ScalarType::float32:
      return 4;
    case ScalarType::float64:
      return 8;
  }
  return 0;
}

std::string_view name_of(ScalarType type) {
  switch (type) {
    case ScalarType::int8:
      return "char";
    case ScalarType::uint8:
      return "uchar";
    case ScalarType::int16:
      return "short";
    case ScalarType::uint16:
      return "ushort";
    case ScalarType::int32:
      return "int";
    case ScalarType::uint32:
      return "uint";
    case ScalarType::float32:
      return "float";
    case ScalarType::float64:
      return "double";
  }
  return "?";
}

bool is_integer(ScalarType type) {
  return type != ScalarType::float32 && type != ScalarType::float64;
}

int Element::find_property(std::span<const std::string_view> names) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    for (std::string_view n : names)
      if (properties[i].name == n) return static_cast<int>(i);
  return -1;
}

const Element* Header::find_element(std::string_view name) const {
  for (const Element& e : elements)
    if (e.name == name) return &e;
  return nullptr;
}

Header parse_ply_header(std::string_view bytes, const std::string& name) {
  return HeaderParser(bytes, name).parse();
}

}  // namespace quadrics::io::ply
