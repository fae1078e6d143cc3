#include "render/ply_check.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace loupe {
namespace {

// Real headers are a few dozen lines; the bound only ends the search in a large file that has none.
constexpr std::size_t kMaxHeaderBytes = 1 << 20;

enum class Encoding { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct ScalarType {
  int bytes = 0;
  bool integral = false;
  bool is_signed = false;
};

// The format's type names, old (char, uchar, ...) and new (int8, uint8, ...).
std::optional<ScalarType> scalar_type(std::string_view name) {
  struct Named {
    std::string_view name;
    ScalarType type;
  };
  static constexpr Named kTypes[] = {
      {"char", {1, true, true}},     {"int8", {1, true, true}},     {"uchar", {1, true, false}},
      {"uint8", {1, true, false}},   {"short", {2, true, true}},    {"int16", {2, true, true}},
      {"ushort", {2, true, false}},  {"uint16", {2, true, false}},  {"int", {4, true, true}},
      {"int32", {4, true, true}},    {"uint", {4, true, false}},    {"uint32", {4, true, false}},
      {"float", {4, false, true}},   {"float32", {4, false, true}}, {"double", {8, false, true}},
      {"float64", {8, false, true}},
  };
  for (const auto& t : kTypes) {
    if (t.name == name) return t.type;
  }
  return std::nullopt;
}

struct Property {
  std::string name;
  ScalarType value;
  std::optional<ScalarType> list_count;  // set for "property list COUNT_TYPE ITEM_TYPE NAME"
};

struct Element {
  std::string name;
  unsigned long long count = 0;
  std::vector<Property> properties;
};

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t pos = 0;
  while (pos < line.size()) {
    while (pos < line.size() && (line[pos] == ' ' || line[pos] == '\t')) ++pos;
    const std::size_t begin = pos;
    while (pos < line.size() && line[pos] != ' ' && line[pos] != '\t') ++pos;
    if (pos > begin) words.push_back(line.substr(begin, pos - begin));
  }
  return words;
}

bool is_whole_number(std::string_view word) {
  if (word.empty() || word.size() > 19) return false;
  for (char c : word) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

// Element and property names as every exporter writes them (vertex, face, vertex_indices, nx):
// Assimp read a name that began with a long run of digits ("element 999...9vertex 4") as a
// count, and asked for 100 GB.
bool is_name(std::string_view word) {
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (word.empty() || !letter(word[0])) return false;
  for (char c : word) {
    if (!letter(c) && !(c >= '0' && c <= '9') && c != '-' && c != '.') return false;
  }
  return true;
}

class PlyChecker {
 public:
  explicit PlyChecker(std::string bytes) : bytes_(std::move(bytes)) {}

  void check() {
    read_header();
    if (encoding_ == Encoding::kAscii) {
      check_ascii_body();
    } else {
      check_binary_body();
    }
  }

 private:
  // --- header ---

  void read_header() {
    std::size_t pos = 0;
    int number = 0;
    bool format_seen = false;
    while (pos < bytes_.size() && pos < kMaxHeaderBytes) {
      std::size_t end = bytes_.find('\n', pos);
      if (end == std::string::npos) break;
      std::string_view line(bytes_.data() + pos, end - pos);
      pos = end + 1;
      ++number;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (number == 1) {
        if (line != "ply") throw Error("not a PLY file (the first line is not \"ply\")");
        continue;
      }
      const auto words = words_of(line);
      if (words.empty()) continue;
      const std::string_view keyword = words[0];
      if (keyword == "comment" || keyword == "obj_info") continue;
      if (keyword == "end_header") {
        if (words.size() != 1) refuse_header(number, "words after end_header");
        if (!format_seen) refuse_header(number, "no format line before end_header");
        body_begin_ = pos;
        check_counts_fit_the_body();
        return;
      }
      if (keyword == "format") {
        if (format_seen) refuse_header(number, "a second format line");
        if (!elements_.empty()) refuse_header(number, "the format line comes after an element");
        read_format(number, words);
        format_seen = true;
      } else if (keyword == "element") {
        read_element(number, words);
      } else if (keyword == "property") {
        read_property(number, words);
      } else {
        refuse_header(number, "unknown keyword '" + std::string(keyword) + "'");
      }
    }
    throw Error("PLY header without end_header (a truncated or damaged file)");
  }

  void read_format(int number, const std::vector<std::string_view>& words) {
    if (words.size() != 3) refuse_header(number, "expected 'format ENCODING 1.0'");
    if (words[1] == "ascii") {
      encoding_ = Encoding::kAscii;
    } else if (words[1] == "binary_little_endian") {
      encoding_ = Encoding::kBinaryLittleEndian;
    } else if (words[1] == "binary_big_endian") {
      encoding_ = Encoding::kBinaryBigEndian;
    } else {
      refuse_header(number, "unknown encoding '" + std::string(words[1]) + "'");
    }
    if (words[2] != "1.0") refuse_header(number, "version '" + std::string(words[2]) + "' (only 1.0 exists)");
  }

  void read_element(int number, const std::vector<std::string_view>& words) {
    if (words.size() != 3) refuse_header(number, "expected 'element NAME COUNT'");
    close_element(number);
    // Assimp sizes its arrays from an element's first declaration and writes every later one
    // into them: a name declared twice corrupted its heap.
    if (!is_name(words[1])) refuse_header(number, "'" + std::string(words[1]) + "' is not an element name");
    for (const auto& e : elements_) {
      if (e.name == words[1]) refuse_header(number, "element '" + e.name + "' declared twice");
    }
    if (!is_whole_number(words[2])) {
      refuse_header(number, "element count '" + std::string(words[2]) + "' is not a whole number");
    }
    elements_.push_back({std::string(words[1]), std::stoull(std::string(words[2])), {}});
  }

  void read_property(int number, const std::vector<std::string_view>& words) {
    if (elements_.empty()) refuse_header(number, "a property before any element");
    Element& element = elements_.back();
    Property property;
    if (words.size() >= 2 && words[1] == "list") {
      if (words.size() != 5) refuse_header(number, "expected 'property list COUNT_TYPE ITEM_TYPE NAME'");
      property.list_count = type_named(number, words[2]);
      if (!property.list_count->integral) {
        refuse_header(number, "a list's count type '" + std::string(words[2]) + "' is not an integer type");
      }
      property.value = type_named(number, words[3]);
      property.name = words[4];
    } else {
      if (words.size() != 3) refuse_header(number, "expected 'property TYPE NAME'");
      property.value = type_named(number, words[1]);
      property.name = words[2];
    }
    if (!is_name(property.name)) refuse_header(number, "'" + property.name + "' is not a property name");
    for (const auto& p : element.properties) {
      if (p.name == property.name) {
        refuse_header(number, "property '" + p.name + "' of element '" + element.name + "' declared twice");
      }
    }
    element.properties.push_back(std::move(property));
  }

  ScalarType type_named(int number, std::string_view name) const {
    const auto type = scalar_type(name);
    if (!type) refuse_header(number, "unknown type '" + std::string(name) + "'");
    return *type;
  }

  // An element with entries but no properties would take no bytes per entry.
  void close_element(int number) const {
    if (!elements_.empty() && elements_.back().count > 0 && elements_.back().properties.empty()) {
      refuse_header(number, "element '" + elements_.back().name + "' has no properties");
    }
  }

  // Every entry takes at least one byte, in text or binary: a count beyond the body is refused
  // before anyone allocates for it (Assimp would ask for gigabytes).
  void check_counts_fit_the_body() const {
    close_element(0);
    const unsigned long long body = bytes_.size() - body_begin_;
    for (const auto& element : elements_) {
      if (element.count > body) {
        throw Error("PLY element '" + element.name + "' claims " + std::to_string(element.count) +
                    " entries in a body of " + std::to_string(body) + " bytes");
      }
    }
  }

  [[noreturn]] static void refuse_header(int number, const std::string& why) {
    throw Error("PLY header" + (number > 0 ? " line " + std::to_string(number) : std::string()) + ": " + why);
  }

  // --- body ---

  [[noreturn]] static void refuse_entry(const Element& element, unsigned long long entry, const std::string& why) {
    throw Error("PLY element '" + element.name + "' entry " + std::to_string(entry) + ": " + why);
  }

  // Assimp reads the first item of a list it takes for a scalar (a face's material index, say)
  // whatever the list's length, and a face needs vertices: an empty list is refused.
  static void check_list_count(const Element& element, unsigned long long entry, const Property& property,
                               long double count) {
    if (count < 0) refuse_entry(element, entry, "list '" + property.name + "' has a negative count");
    if (count == 0) refuse_entry(element, entry, "list '" + property.name + "' is empty");
  }

  void check_ascii_body() const {
    std::size_t pos = body_begin_;
    for (const auto& element : elements_) {
      for (unsigned long long entry = 0; entry < element.count; ++entry) {
        std::string_view line;
        std::vector<std::string_view> words;
        while (words.empty()) {  // blank lines between entries are passed over
          if (pos >= bytes_.size()) {
            refuse_entry(element, entry, "the file ends (" + std::to_string(element.count) + " declared)");
          }
          std::size_t end = bytes_.find('\n', pos);
          if (end == std::string::npos) end = bytes_.size();
          line = std::string_view(bytes_.data() + pos, end - pos);
          pos = end + 1;
          if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
          words = words_of(line);
        }
        std::size_t w = 0;
        const auto next_value = [&](const Property& property, ScalarType type) {
          if (w >= words.size()) refuse_entry(element, entry, "the line ends before '" + property.name + "'");
          return ascii_value(element, entry, property, type, words[w++]);
        };
        for (const auto& property : element.properties) {
          if (property.list_count) {
            const long double count = next_value(property, *property.list_count);
            check_list_count(element, entry, property, count);
            if (count > static_cast<long double>(words.size() - w)) {
              refuse_entry(element, entry, "list '" + property.name + "' claims more items than the line holds");
            }
            for (long long k = 0; k < static_cast<long long>(count); ++k) next_value(property, property.value);
          } else {
            next_value(property, property.value);
          }
        }
        if (w != words.size()) {
          refuse_entry(element, entry, std::to_string(words.size() - w) + " words after its last property");
        }
      }
    }
  }

  // A value of its type: integral types take whole numbers within their range.
  static long double ascii_value(const Element& element, unsigned long long entry, const Property& property,
                                 ScalarType type, std::string_view word) {
    const std::string text(word);
    char* end = nullptr;
    errno = 0;
    if (type.integral) {
      const long long value = std::strtoll(text.c_str(), &end, 10);
      const int bits = 8 * type.bytes;
      const long long lowest = type.is_signed ? -(1LL << (bits - 1)) : 0;
      const long long highest = type.is_signed ? (1LL << (bits - 1)) - 1 : (1LL << bits) - 1;
      if (end != text.c_str() + text.size() || errno == ERANGE || value < lowest || value > highest) {
        refuse_entry(element, entry, "'" + text + "' is not a value of " + property.name + "'s integer type");
      }
      return static_cast<long double>(value);
    }
    const double value = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || text.empty()) {
      refuse_entry(element, entry, "'" + text + "' is not a number (" + property.name + ")");
    }
    return value;
  }

  void check_binary_body() const {
    std::size_t pos = body_begin_;
    for (const auto& element : elements_) {
      for (unsigned long long entry = 0; entry < element.count; ++entry) {
        for (const auto& property : element.properties) {
          unsigned long long items = 1;
          if (property.list_count) {
            const ScalarType count_type = *property.list_count;
            if (bytes_.size() - pos < static_cast<std::size_t>(count_type.bytes)) {
              refuse_entry(element, entry, "the file ends in list '" + property.name + "'");
            }
            const long double count = binary_integer(pos, count_type);
            pos += count_type.bytes;
            check_list_count(element, entry, property, count);
            items = static_cast<unsigned long long>(count);
          }
          const std::size_t left = bytes_.size() - pos;
          if (items > left / static_cast<std::size_t>(property.value.bytes)) {
            refuse_entry(element, entry,
                         "the file ends in '" + property.name + "' (" + std::to_string(element.count) + " declared)");
          }
          pos += items * property.value.bytes;
        }
      }
    }
  }

  long double binary_integer(std::size_t pos, ScalarType type) const {
    std::uint64_t raw = 0;
    for (int b = 0; b < type.bytes; ++b) {
      const int from = encoding_ == Encoding::kBinaryLittleEndian ? type.bytes - 1 - b : b;
      raw = (raw << 8) | static_cast<unsigned char>(bytes_[pos + from]);
    }
    if (type.is_signed && (raw >> (8 * type.bytes - 1)) != 0) {
      return static_cast<long double>(raw) - std::ldexp(1.0L, 8 * type.bytes);
    }
    return static_cast<long double>(raw);
  }

  const std::string bytes_;
  Encoding encoding_ = Encoding::kAscii;
  std::vector<Element> elements_;
  std::size_t body_begin_ = 0;
};

}  // namespace

void check_ply_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error("cannot open the file");
  PlyChecker(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())).check();
}

}  // namespace loupe
