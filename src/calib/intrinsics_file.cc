#include "calib/intrinsics_file.h"

#include <array>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iterator>
#include <opencv2/core/persistence.hpp>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

#include "calib/file_storage_reading.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::calib {
namespace {

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

cv::Mat column(const std::vector<double>& v) {
  cv::Mat m(static_cast<int>(v.size()), 1, CV_64F);
  for (std::size_t i = 0; i < v.size(); ++i) m.at<double>(static_cast<int>(i)) = v[i];
  return m;
}

// Strings through write() rather than operator<<, which would read a leading '{' or '[' as the
// start of a structure.
void put(cv::FileStorage& fs, const std::string& key, const std::string& value) { fs.write(key, value); }

cv::Mat extrinsics_matrix(const IntrinsicsCalibration& c) {
  cv::Mat m(static_cast<int>(c.rvecs.size()), 6, CV_64F);
  for (int i = 0; i < m.rows; ++i) {
    for (int k = 0; k < 3; ++k) {
      m.at<double>(i, k) = c.rvecs[static_cast<std::size_t>(i)][k];
      m.at<double>(i, 3 + k) = c.tvecs[static_cast<std::size_t>(i)][k];
    }
  }
  return m;
}

// --- reading ---------------------------------------------------------------------------------

// What the interpretation of a file needs from either syntax. fail() names the file and key.
class Source {
 public:
  virtual ~Source() = default;
  virtual bool has(const std::string& key) const = 0;
  virtual int integer(const std::string& key) const = 0;
  virtual double real(const std::string& key) const = 0;
  virtual std::string text(const std::string& key) const = 0;
  virtual cv::Mat matrix(const std::string& key) const = 0;  // CV_64F, finite
  [[noreturn]] virtual void fail(const std::string& key, const std::string& message) const = 0;

  int positive_int(const std::string& key) const {
    const int v = integer(key);
    if (v <= 0) fail(key, "expected a positive integer, got " + std::to_string(v));
    return v;
  }
};

std::string shape(const cv::Mat& m) { return std::to_string(m.rows) + "x" + std::to_string(m.cols); }

// {rows, cols, data} into a matrix, for either syntax.
cv::Mat matrix_from(const Source& s, const std::string& key, int rows, int cols, const std::vector<double>& data) {
  if (rows <= 0 || cols <= 0) s.fail(key, "rows and cols must be positive, got " + std::to_string(rows) + " x " + std::to_string(cols));
  if (data.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)) {
    s.fail(key, "data has " + std::to_string(data.size()) + " numbers, rows x cols = " + std::to_string(rows) + " x " +
                    std::to_string(cols) + " needs " + std::to_string(static_cast<long long>(rows) * cols));
  }
  cv::Mat m(rows, cols, CV_64F);
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (!std::isfinite(data[i])) s.fail(key, "matrix has non-finite entries");
    m.at<double>(static_cast<int>(i)) = data[i];
  }
  return m;
}

// OpenCV FileStorage (YAML with the %YAML:1.0 header, or XML / JSON).
class FileStorageSource final : public Source {
 public:
  explicit FileStorageSource(const std::string& file) : file_(file) {
    try {
      check_yaml_text();
      if (!fs_.open(file_, cv::FileStorage::READ)) throw Error(file_ + ": cannot open as OpenCV FileStorage YAML");
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(file_ + ": not a valid OpenCV FileStorage file: " + file_storage_error_reason(e));
    }
    // FileNode::operator[] asserts on anything but a map: a top level of a list or a scalar.
    if (!fs_.root().isMap()) throw Error(file_ + ": expected keys (key: value) at the top level");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const override {
    throw Error(file_ + ": " + key + ": " + message);
  }

  bool has(const std::string& key) const override {
    const cv::FileNode n = fs_[key];
    return !n.empty() && !n.isNone();
  }

  int integer(const std::string& key) const override {
    const cv::FileNode n = node(key);
    if (!n.isInt()) fail(key, "expected an integer");
    return static_cast<int>(n);
  }

  double real(const std::string& key) const override {
    const cv::FileNode n = node(key);
    if (!n.isReal() && !n.isInt()) fail(key, "expected a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  }

  std::string text(const std::string& key) const override {
    const cv::FileNode n = node(key);
    if (!n.isString()) fail(key, "expected a string");
    return static_cast<std::string>(n);
  }

  cv::Mat matrix(const std::string& key) const override {
    const cv::FileNode n = node(key);
    if (!n.isMap()) fail(key, "expected an !!opencv-matrix (rows, cols, dt, data)");
    // A ROS-style {rows, cols, data} map (no dt) in a file with the OpenCV header.
    if (n["dt"].empty() && !n["rows"].empty() && !n["data"].empty()) return ros_style(key, n);
    cv::Mat m;
    try {
      m = read_opencv_matrix(n);
    } catch (const std::exception& e) {
      fail(key, std::string("expected an !!opencv-matrix: ") + e.what());
    }
    if (m.empty()) fail(key, "expected an !!opencv-matrix (rows, cols, dt, data)");
    if (m.channels() != 1) fail(key, "expected a single-channel matrix");
    m.convertTo(m, CV_64F);
    if (!cv::checkRange(m)) fail(key, "matrix has non-finite entries");
    return m;
  }

 private:
  cv::FileNode node(const std::string& key) const {
    if (!has(key)) fail(key, "missing required key");
    return fs_[key];
  }

  cv::Mat ros_style(const std::string& key, const cv::FileNode& n) const {
    if (!n["rows"].isInt() || !n["cols"].isInt()) fail(key, "rows and cols must be integers");
    const cv::FileNode data = n["data"];
    if (!data.isSeq()) fail(key, "data must be a sequence of numbers");
    std::vector<double> values;
    for (auto it = data.begin(); it != data.end(); ++it) {
      if (!(*it).isReal() && !(*it).isInt()) fail(key, "data must be a sequence of numbers");
      values.push_back(static_cast<double>(*it));
    }
    return matrix_from(*this, key, static_cast<int>(n["rows"]), static_cast<int>(n["cols"]), values);
  }

  // YAML (not XML or JSON) goes through the single-document check before OpenCV's parser, which
  // can spin for ever on some malformed files.
  void check_yaml_text() const {
    std::ifstream in(file_, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.compare(0, 5, "%YAML") != 0) return;
    try {
      check_single_yaml_document(text);
    } catch (const std::runtime_error& e) {
      throw Error(file_ + ": not a valid OpenCV FileStorage file: " + e.what());
    }
  }

  std::string file_;
  cv::FileStorage fs_;
};

// --- plain YAML, as ROS writes camera_info -----------------------------------------------------

// cv::FileStorage reads ROS's files once given a %YAML:1.0 header, but not the block sequences
// ("data:" then "- 1.0" lines at the key's indentation) that PyYAML writes, as rospy's
// camera_info_manager saves them: hence this reader of the small subset those files use.

// A node of the YAML subset ROS camera_info files use: block maps, flow (or block) sequences of
// scalars, plain or quoted scalars. Anything else is an error with its line, never a guess.
struct YamlNode {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  int line = 0;
  std::string scalar;
  std::vector<std::string> items;
  // A map's keys and values, in file order. Two vectors, not one of pairs: a pair needs YamlNode
  // complete here, which only vector itself does not (clang's libstdc++ build refuses the pair).
  std::vector<std::string> keys;
  std::vector<YamlNode> values;

  const YamlNode* find(const std::string& key) const {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) return &values[i];
    }
    return nullptr;
  }
};

class PlainYamlParser {
 public:
  PlainYamlParser(std::string file, const std::string& text) : file_(std::move(file)) { split(text); }

  YamlNode parse() {
    if (lines_.empty()) fail(1, "the file is empty");
    YamlNode root = block(lines_[0].indent);
    if (at_ < lines_.size()) fail(lines_[at_].number, "bad indentation");
    if (root.kind != YamlNode::Kind::kMap) fail(root.line, "expected keys (key: value) at the top level");
    return root;
  }

 private:
  struct Line {
    int number, indent;
    std::string text;  // without the indentation and any comment
  };

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw Error(file_ + ": line " + std::to_string(line) +
                ": cannot read as ROS camera_info YAML (an OpenCV FileStorage file starts with %YAML:1.0): " + what);
  }

  static std::string trim(const std::string& s) {
    const std::size_t a = s.find_first_not_of(" \t");
    if (a == std::string::npos) return "";
    return s.substr(a, s.find_last_not_of(" \t") - a + 1);
  }

  // Cuts a comment: '#' outside quotes, at the start or after white space.
  static std::string strip_comment(const std::string& s) {
    char quote = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const char c = s[i];
      if (quote) {
        if (c == '\\' && quote == '"') ++i;
        else if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
        return s.substr(0, i);
      }
    }
    return s;
  }

  void split(const std::string& text) {
    std::size_t start = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;  // a UTF-8 byte order mark
    int number = 0;
    bool content = false;
    while (start <= text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      std::string raw = text.substr(start, end - start);
      start = end + 1;
      ++number;
      if (!raw.empty() && raw.back() == '\r') raw.pop_back();
      std::size_t indent = 0;
      while (indent < raw.size() && (raw[indent] == ' ' || raw[indent] == '\t')) {
        if (raw[indent] == '\t') {
          if (!trim(strip_comment(raw)).empty()) fail(number, "a tab in the indentation");
          break;
        }
        ++indent;
      }
      const std::string body = trim(strip_comment(raw.substr(std::min(indent, raw.size()))));
      if (body.empty()) continue;
      if (!content && (body[0] == '%' || body == "---")) continue;  // directives, document start
      if (body == "---") fail(number, "a second YAML document");
      if (body == "...") break;
      content = true;
      lines_.push_back({number, static_cast<int>(indent), body});
    }
  }

  // A block map or block sequence whose lines are at this indentation.
  YamlNode block(int indent) {
    const Line& first = lines_[at_];
    if (first.text == "-" || first.text.rfind("- ", 0) == 0) return block_sequence(indent);
    YamlNode map;
    map.kind = YamlNode::Kind::kMap;
    map.line = first.number;
    while (at_ < lines_.size() && lines_[at_].indent == indent) {
      const Line line = lines_[at_++];
      if (line.text == "-" || line.text.rfind("- ", 0) == 0) fail(line.number, "a sequence item among keys");
      std::string key, rest;
      split_key(line, key, rest);
      if (const YamlNode* seen = map.find(key)) {
        fail(line.number, "duplicate key '" + key + "' (first on line " + std::to_string(seen->line) + ")");
      }
      YamlNode value;
      value.line = line.number;
      if (rest.empty()) {
        // A nested block; a sequence may also sit at the key's own indentation (PyYAML writes so).
        const bool nested = at_ < lines_.size() && lines_[at_].indent > indent;
        const bool same_level_sequence = at_ < lines_.size() && lines_[at_].indent == indent &&
                                         (lines_[at_].text == "-" || lines_[at_].text.rfind("- ", 0) == 0);
        if (nested || same_level_sequence) {
          value = block(lines_[at_].indent);
          value.line = line.number;
        }
      } else if (rest[0] == '[') {
        value = flow_sequence(rest, line.number);
      } else {
        value = scalar(rest, line.number);
      }
      if (at_ < lines_.size() && lines_[at_].indent > indent) fail(lines_[at_].number, "unexpected indentation");
      map.keys.push_back(key);
      map.values.push_back(std::move(value));
    }
    return map;
  }

  YamlNode block_sequence(int indent) {
    YamlNode seq;
    seq.kind = YamlNode::Kind::kSequence;
    seq.line = lines_[at_].number;
    while (at_ < lines_.size() && lines_[at_].indent == indent &&
           (lines_[at_].text == "-" || lines_[at_].text.rfind("- ", 0) == 0)) {
      const Line& line = lines_[at_++];
      const std::string item = trim(line.text.substr(1));
      if (item.empty() || item[0] == '[' || item.find(": ") != std::string::npos || item.back() == ':') {
        fail(line.number, "sequence items must be numbers or strings");
      }
      seq.items.push_back(scalar(item, line.number).scalar);
    }
    return seq;
  }

  void split_key(const Line& line, std::string& key, std::string& rest) const {
    const std::string& t = line.text;
    std::size_t colon;
    if (t[0] == '"' || t[0] == '\'') {
      const std::size_t close = t.find(t[0], 1);
      if (close == std::string::npos) fail(line.number, "unclosed quote");
      key = t.substr(1, close - 1);
      colon = close + 1;
      if (colon >= t.size() || t[colon] != ':') fail(line.number, "expected 'key: value'");
    } else {
      colon = t.find(": ");
      if (colon == std::string::npos && t.back() == ':') colon = t.size() - 1;
      if (colon == std::string::npos) fail(line.number, "expected 'key: value', got '" + t + "'");
      key = trim(t.substr(0, colon));
    }
    if (key.empty()) fail(line.number, "an empty key");
    rest = trim(t.substr(colon + 1));
  }

  YamlNode scalar(const std::string& text, int line) const {
    YamlNode n;
    n.line = line;
    const char c = text[0];
    if (c == '{') fail(line, "flow maps {...} are not supported");
    if (c == '!' || c == '&' || c == '*') {
      fail(line, "YAML tags, anchors and aliases are not supported ('" + text + "'); an OpenCV file with "
                 "!!opencv-matrix needs its %YAML:1.0 first line");
    }
    if (c == '|' || c == '>') fail(line, "block scalars (| and >) are not supported");
    n.kind = YamlNode::Kind::kScalar;
    if (c == '"' || c == '\'') {
      std::size_t i = 1;
      for (; i < text.size(); ++i) {
        if (c == '"' && text[i] == '\\' && i + 1 < text.size()) {
          const char e = text[++i];
          n.scalar += e == 'n' ? '\n' : e == 't' ? '\t' : e;
        } else if (c == '\'' && text[i] == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
          n.scalar += '\'';
          ++i;
        } else if (text[i] == c) {
          break;
        } else {
          n.scalar += text[i];
        }
      }
      if (i >= text.size()) fail(line, "unclosed quote");
      if (!trim(text.substr(i + 1)).empty()) fail(line, "text after a quoted value");
      return n;
    }
    if (text.find(": ") != std::string::npos) fail(line, "': ' inside a value (quote it)");
    if (text == "~" || text == "null" || text == "Null" || text == "NULL") {
      n.kind = YamlNode::Kind::kNull;
      return n;
    }
    n.scalar = text;
    return n;
  }

  // "[a, b, ...]", possibly over several lines.
  YamlNode flow_sequence(std::string text, int line) {
    char quote = 0;
    std::size_t i = 1;
    for (;;) {
      for (; i < text.size(); ++i) {
        const char c = text[i];
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '[' || c == '{') {
          fail(line, "nested collections are not supported");
        } else if (c == ']') {
          break;
        }
      }
      if (i < text.size()) break;
      if (at_ >= lines_.size()) fail(line, "unclosed '['");
      text += " " + lines_[at_++].text;
    }
    if (!trim(text.substr(i + 1)).empty()) fail(line, "text after ']'");
    YamlNode seq;
    seq.kind = YamlNode::Kind::kSequence;
    seq.line = line;
    const std::string inner = trim(text.substr(1, i - 1));
    if (inner.empty()) return seq;
    std::vector<std::string> parts;
    std::string part;
    quote = 0;
    for (const char c : inner) {
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == ',') {
        parts.push_back(trim(part));
        part.clear();
        continue;
      }
      part += c;
    }
    parts.push_back(trim(part));
    if (parts.back().empty()) parts.pop_back();  // a trailing comma
    for (const std::string& p : parts) {
      if (p.empty()) fail(line, "an empty item in '[...]'");
      seq.items.push_back(scalar(p, line).scalar);
    }
    return seq;
  }

  std::string file_;
  std::vector<Line> lines_;
  std::size_t at_ = 0;
};

std::optional<double> parse_double(std::string s) {
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

std::optional<int> parse_int(std::string s) {
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  int v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

class PlainYamlSource final : public Source {
 public:
  PlainYamlSource(std::string file, const std::string& text) : file_(std::move(file)) {
    root_ = PlainYamlParser(file_, text).parse();
  }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const override {
    const YamlNode* n = root_.find(key);
    throw Error(file_ + ": " + key + ": " + message + (n ? " (line " + std::to_string(n->line) + ")" : ""));
  }

  bool has(const std::string& key) const override {
    const YamlNode* n = root_.find(key);
    return n && n->kind != YamlNode::Kind::kNull;
  }

  int integer(const std::string& key) const override {
    const std::optional<int> v = parse_int(scalar(key));
    if (!v) fail(key, "expected an integer, got '" + scalar(key) + "'");
    return *v;
  }

  double real(const std::string& key) const override {
    const std::optional<double> v = parse_double(scalar(key));
    if (!v) fail(key, "expected a number, got '" + scalar(key) + "'");
    if (!std::isfinite(*v)) fail(key, "expected a finite number");
    return *v;
  }

  std::string text(const std::string& key) const override { return scalar(key); }

  cv::Mat matrix(const std::string& key) const override {
    const YamlNode& n = node(key);
    if (n.kind != YamlNode::Kind::kMap) fail(key, "expected a matrix {rows, cols, data}");
    for (const std::string& k : n.keys) {
      if (k != "rows" && k != "cols" && k != "data") fail(key, "unexpected key '" + k + "' in a matrix {rows, cols, data}");
    }
    const YamlNode* rows = n.find("rows");
    const YamlNode* cols = n.find("cols");
    const YamlNode* data = n.find("data");
    if (!rows || !cols || !data) fail(key, "expected a matrix {rows, cols, data}");
    const std::optional<int> r = rows->kind == YamlNode::Kind::kScalar ? parse_int(rows->scalar) : std::nullopt;
    const std::optional<int> c = cols->kind == YamlNode::Kind::kScalar ? parse_int(cols->scalar) : std::nullopt;
    if (!r || !c) fail(key, "rows and cols must be integers");
    if (data->kind != YamlNode::Kind::kSequence) fail(key, "data must be a sequence [a, b, ...]");
    std::vector<double> values;
    for (const std::string& item : data->items) {
      const std::optional<double> v = parse_double(item);
      if (!v) fail(key, "data: expected a number, got '" + item + "'");
      values.push_back(*v);
    }
    return matrix_from(*this, key, *r, *c, values);
  }

 private:
  const YamlNode& node(const std::string& key) const {
    if (!has(key)) fail(key, "missing required key");
    return *root_.find(key);
  }

  std::string scalar(const std::string& key) const {
    const YamlNode& n = node(key);
    if (n.kind != YamlNode::Kind::kScalar) fail(key, "expected a single value");
    return n.scalar;
  }

  std::string file_;
  YamlNode root_;
};

std::string read_text(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// OpenCV's formats announce themselves on their first line; anything else is read as ROS's.
bool is_opencv_storage(const std::string& text) {
  const std::size_t a = text.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return false;
  return text.compare(a, 6, "%YAML:") == 0 || text[a] == '<' || text[a] == '{';
}

IntrinsicsFile interpret(const Source& r) {
  IntrinsicsFile f;
  const bool has_w = r.has("image_width"), has_h = r.has("image_height");
  if (has_w != has_h) {
    const char* missing = has_w ? "image_height" : "image_width";
    r.fail(missing, std::string("missing while ") + (has_w ? "image_width" : "image_height") +
                        " is given (give both or neither)");
  }
  if (has_w) {
    f.image_width = r.positive_int("image_width");
    f.image_height = r.positive_int("image_height");
  }
  const cv::Mat K = r.matrix("camera_matrix");
  if (K.rows != 3 || K.cols != 3) r.fail("camera_matrix", "expected a 3x3 matrix, got " + shape(K));
  if (K.at<double>(1, 0) != 0.0 || K.at<double>(2, 0) != 0.0 || K.at<double>(2, 1) != 0.0 ||
      K.at<double>(2, 2) != 1.0) {
    r.fail("camera_matrix", "expected an upper-triangular K with K[2][2] = 1");
  }
  if (!(K.at<double>(0, 0) > 0.0) || !(K.at<double>(1, 1) > 0.0)) {
    r.fail("camera_matrix", "focal lengths fx, fy must be > 0");
  }
  const cv::Mat d = r.matrix("distortion_coefficients");
  const int n = static_cast<int>(d.total());
  if (r.has("distortion_model")) {
    // ROS's names for OpenCV's models; its fisheye "equidistant" and others are different models.
    const std::string model = r.text("distortion_model");
    const int terms = model == "plumb_bob" ? 5 : model == "rational_polynomial" ? 8 : 0;
    if (terms == 0) {
      r.fail("distortion_model", "'" + model + "' is not supported (plumb_bob, or rational_polynomial with k4-k6 = 0: "
                                 "loupe's pinhole model holds k1, k2, p1, p2, k3)");
    }
    if (n != terms) {
      r.fail("distortion_coefficients", "distortion_model " + model + " has " + std::to_string(terms) +
                                            " terms, got " + shape(d));
    }
  }
  if ((d.rows != 1 && d.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
    r.fail("distortion_coefficients", "expected a vector of 4, 5, 8, 12 or 14 terms, got " + shape(d));
  }
  static const char* const kNames[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1",
                                       "s2", "s3", "s4", "tau_x", "tau_y"};
  std::array<double, 5> dist{0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const double v = d.at<double>(i);
    if (i < 5) {
      dist[static_cast<std::size_t>(i)] = v;
    } else if (v != 0.0) {
      r.fail("distortion_coefficients",
             std::string(kNames[i]) + " = " + std::to_string(v) +
                 " is not zero: the rational / thin-prism / tilted models are not supported (PinholeIntrinsics "
                 "holds k1, k2, p1, p2, k3)");
    }
  }
  Eigen::Matrix3d k;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) k(row, col) = K.at<double>(row, col);
  }
  f.intrinsics = PinholeIntrinsics::from_K(k, dist);
  if (r.has("avg_reprojection_error")) {
    f.avg_reprojection_error = r.real("avg_reprojection_error");
    if (*f.avg_reprojection_error < 0) r.fail("avg_reprojection_error", "must be >= 0");
  }
  if (r.has("camera_name")) f.camera_name = r.text("camera_name");
  // ROS's rectification and projection (for rectified images) are not part of the model.
  if (r.has("rectification_matrix")) {
    const cv::Mat R = r.matrix("rectification_matrix");
    if (R.rows != 3 || R.cols != 3) r.fail("rectification_matrix", "expected a 3x3 matrix, got " + shape(R));
  }
  if (r.has("projection_matrix")) {
    const cv::Mat P = r.matrix("projection_matrix");
    if (P.rows != 3 || P.cols != 4) r.fail("projection_matrix", "expected a 3x4 matrix, got " + shape(P));
  }
  return f;
}

}  // namespace

IntrinsicsFile load_intrinsics_yaml(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(file + ": no such file");
  const std::string text = read_text(file);
  if (!is_opencv_storage(text)) return interpret(PlainYamlSource(file, text));
  try {
    return interpret(FileStorageSource(file));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // Whatever else OpenCV asserts on while the keys are read: the file is refused, named.
    throw Error(file + ": not a valid OpenCV FileStorage file: " + file_storage_error_reason(e));
  }
}

void write_intrinsics_yaml(const std::filesystem::path& path, const IntrinsicsRun& run) {
  const IntrinsicsCalibration& c = run.calibration;
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  put(fs, "calibration_time", utc_now());
  fs << "nframes" << static_cast<int>(run.views.size());
  fs << "image_width" << c.image_size.width;
  fs << "image_height" << c.image_size.height;
  fs << "board_width" << run.board_size.width;
  fs << "board_height" << run.board_size.height;
  fs.writeComment("square_size in mm; the translations of extrinsic_parameters too");
  fs << "square_size" << run.square_mm;
  if (run.options.fix_aspect) fs << "aspectRatio" << run.options.aspect_ratio;
  fs.writeComment("flags: " + run.options.describe_flags());
  fs << "flags" << c.flags;
  fs << "camera_matrix" << cv::Mat(c.camera_matrix);
  fs << "distortion_coefficients" << column(c.distortion);
  fs << "avg_reprojection_error" << c.rms_px;
  fs << "per_view_reprojection_errors" << column(c.per_view_rms_px);
  fs.writeComment("a set of 6-tuples (rotation vector + translation vector) for each view");
  fs << "extrinsic_parameters" << extrinsics_matrix(c);

  fs.writeComment("standard deviations (calibrateCameraExtended; 0 for fixed parameters)");
  fs << "intrinsics_std_deviations" << "{";
  fs << "fx" << c.std_deviations.fx << "fy" << c.std_deviations.fy;
  fs << "cx" << c.std_deviations.cx << "cy" << c.std_deviations.cy;
  fs << "distortion_coefficients" << column(c.std_deviations.distortion);
  fs << "}";
  fs.writeComment("OpenCV's order: fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4, tau_x, tau_y");
  fs << "std_deviations_intrinsics" << column(c.std_deviations.opencv);

  put(fs, "source", run.source);
  if (!run.detection.empty()) put(fs, "detection", run.detection);
  fs << "view_names" << "[";
  for (const CalibrationView& v : run.views) put(fs, "", v.name);
  fs << "]";
  fs << "failed_views" << "[";
  for (const FailedView& v : run.failed_views) {
    fs << "{";
    put(fs, "image", v.name);
    put(fs, "reason", v.reason);
    fs << "}";
  }
  fs << "]";
  if (run.hold_out) {
    const HoldOutCheck& h = *run.hold_out;
    std::vector<int> a(h.views_a.begin(), h.views_a.end()), b(h.views_b.begin(), h.views_b.end());
    fs.writeComment("hold-out: calibrations on the even and odd views; distances between their projections (px),");
    fs.writeComment("after the best-fitting rotation between the two camera frames (rotation_deg)");
    fs << "hold_out" << "{";
    fs << "views_a" << a << "views_b" << b;
    fs << "max_px" << h.max_px << "rms_px" << h.rms_px;
    fs << "samples" << h.samples << "not_inverted" << h.not_inverted;
    fs.writeComment("the same over the pixels inside at least one view's board");
    fs << "covered_max_px" << h.covered_max_px << "covered_rms_px" << h.covered_rms_px;
    fs << "covered_samples" << h.covered_samples;
    fs << "rotation_deg" << h.rotation_deg;
    fs << "camera_matrix_a" << cv::Mat(h.a.camera_matrix);
    fs << "distortion_coefficients_a" << column(h.a.distortion);
    fs << "avg_reprojection_error_a" << h.a.rms_px;
    fs << "camera_matrix_b" << cv::Mat(h.b.camera_matrix);
    fs << "distortion_coefficients_b" << column(h.b.distortion);
    fs << "avg_reprojection_error_b" << h.b.rms_px;
    fs << "}";
  } else {
    put(fs, "hold_out_skipped", run.hold_out_skipped);
  }
  const std::string text = fs.releaseAndGetString();
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  write_file_atomically(path, text);
}

namespace {

// The shortest text that reads back as the same double.
std::string number(double v) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  LOUPE_CHECK(ec == std::errc(), "to_chars failed");
  return std::string(buf, end);
}

std::string ros_matrix(const char* key, int rows, int cols, const std::vector<double>& data) {
  std::string s = std::string(key) + ":\n  rows: " + std::to_string(rows) + "\n  cols: " + std::to_string(cols) +
                  "\n  data: [";
  for (std::size_t i = 0; i < data.size(); ++i) s += (i ? ", " : "") + number(data[i]);
  return s + "]\n";
}

}  // namespace

void write_ros_camera_info_yaml(const std::filesystem::path& path, const std::string& camera_name,
                                const PinholeIntrinsics& in, cv::Size image_size) {
  const std::string file = path.string();
  if (camera_name.empty()) throw Error(file + ": camera_name is empty");
  for (const char c : camera_name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.' && c != '/') {
      throw Error(file + ": camera_name '" + camera_name +
                  "': only letters, digits and _ - . / are allowed (ROS names)");
    }
  }
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw Error(file + ": image size must be positive, got " + std::to_string(image_size.width) + " x " +
                std::to_string(image_size.height));
  }
  const std::vector<double> K{in.fx, in.s, in.cx, 0, in.fy, in.cy, 0, 0, 1};
  for (const double v : K) {
    if (!std::isfinite(v)) throw Error(file + ": camera matrix has non-finite entries");
  }
  if (!(in.fx > 0) || !(in.fy > 0)) throw Error(file + ": focal lengths fx, fy must be > 0");
  const std::vector<double> D(in.distortion.begin(), in.distortion.end());
  for (const double v : D) {
    if (!std::isfinite(v)) throw Error(file + ": distortion coefficients are not finite");
  }
  std::string text = "image_width: " + std::to_string(image_size.width) + "\n";
  text += "image_height: " + std::to_string(image_size.height) + "\n";
  text += "camera_name: " + camera_name + "\n";
  text += ros_matrix("camera_matrix", 3, 3, K);
  text += "distortion_model: plumb_bob\n";
  text += ros_matrix("distortion_coefficients", 1, 5, D);
  text += ros_matrix("rectification_matrix", 3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  text += ros_matrix("projection_matrix", 3, 4, {in.fx, in.s, in.cx, 0, 0, in.fy, in.cy, 0, 0, 0, 1, 0});
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  write_file_atomically(path, text);
}

}  // namespace loupe::calib
