#include "core/json_reader.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "core/error.h"

namespace loupe {
namespace {

const char* type_name(const nlohmann::json& v) { return v.type_name(); }

}  // namespace

JsonNode::JsonNode(const nlohmann::json& value, std::string file, std::string path)
    : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

nlohmann::json JsonNode::parse_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::exception& e) {
    // parse_error for the syntax, out_of_range for a number no double holds ("1e999").
    throw Error(file.string() + ": invalid JSON: " + e.what());
  }
}

void JsonNode::fail(const std::string& message) const {
  std::string where = file_.empty() ? std::string("<json>") : file_;
  if (!path_.empty()) where += ": " + path_;
  throw Error(where + ": " + message);
}

std::string JsonNode::child_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}
std::string JsonNode::child_path(std::size_t index) const {
  return path_ + "[" + std::to_string(index) + "]";
}

bool JsonNode::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonNode JsonNode::at(const std::string& key) const {
  if (!value_->is_object()) fail(std::string("expected an object, got ") + type_name(*value_));
  auto it = value_->find(key);
  if (it == value_->end()) {
    JsonNode(*value_, file_, child_path(key)).fail("missing required key");
  }
  return JsonNode(*it, file_, child_path(key));
}

std::optional<JsonNode> JsonNode::find(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return at(key);
}

JsonNode JsonNode::at(std::size_t index) const {
  if (!value_->is_array()) fail(std::string("expected an array, got ") + type_name(*value_));
  if (index >= value_->size()) {
    fail("index " + std::to_string(index) + " out of range (size " +
         std::to_string(value_->size()) + ")");
  }
  return JsonNode((*value_)[index], file_, child_path(index));
}

std::size_t JsonNode::size() const {
  if (!value_->is_array()) fail(std::string("expected an array, got ") + type_name(*value_));
  return value_->size();
}

std::vector<JsonNode> JsonNode::items() const {
  std::vector<JsonNode> out;
  const std::size_t n = size();
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(at(i));
  return out;
}

std::vector<std::string> JsonNode::keys() const {
  if (!value_->is_object()) fail(std::string("expected an object, got ") + type_name(*value_));
  std::vector<std::string> out;
  for (auto it = value_->begin(); it != value_->end(); ++it) out.push_back(it.key());
  return out;
}

std::string JsonNode::as_string() const {
  if (!value_->is_string()) fail(std::string("expected a string, got ") + type_name(*value_));
  return value_->get<std::string>();
}

double JsonNode::as_double() const {
  if (!value_->is_number()) fail(std::string("expected a number, got ") + type_name(*value_));
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

int JsonNode::as_int() const {
  if (!value_->is_number_integer()) {
    fail(std::string("expected an integer, got ") + type_name(*value_));
  }
  const auto v = value_->get<long long>();
  if (v < INT32_MIN || v > INT32_MAX) fail("integer out of range");
  return static_cast<int>(v);
}

bool JsonNode::as_bool() const {
  if (!value_->is_boolean()) fail(std::string("expected true or false, got ") + type_name(*value_));
  return value_->get<bool>();
}

std::vector<double> JsonNode::as_doubles(std::optional<std::size_t> expected_size) const {
  if (!value_->is_array()) fail(std::string("expected an array of numbers, got ") + type_name(*value_));
  if (expected_size && value_->size() != *expected_size) {
    fail("expected " + std::to_string(*expected_size) + " numbers, got " +
         std::to_string(value_->size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < value_->size(); ++i) out.push_back(at(i).as_double());
  return out;
}

Eigen::MatrixXd JsonNode::as_matrix(int rows, int cols) const {
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  if (!value_->is_array() || value_->size() != static_cast<std::size_t>(rows)) {
    fail("expected " + shape + " matrix (nested rows)");
  }
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    const auto& row = (*value_)[r];
    if (!row.is_array() || row.size() != static_cast<std::size_t>(cols)) {
      fail("expected " + shape + " matrix (nested rows)");
    }
    for (int c = 0; c < cols; ++c) {
      m(r, c) = at(r).at(c).as_double();
    }
  }
  return m;
}

Eigen::Isometry3d JsonNode::as_isometry() const {
  const Eigen::Matrix4d m = as_matrix(4, 4);
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthogonality = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6) {
    fail("expected a rigid transform: rotation part is not orthonormal (|R^T R - I| = " +
         std::to_string(orthogonality) + ")");
  }
  if (r.determinant() < 0) fail("expected a rigid transform: rotation part is a reflection");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    fail("expected a rigid transform: last row must be [0, 0, 0, 1]");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

double JsonNode::get_double(const std::string& key, double fallback) const {
  return has(key) ? at(key).as_double() : fallback;
}

std::string JsonNode::get_string(const std::string& key, const std::string& fallback) const {
  return has(key) ? at(key).as_string() : fallback;
}

JsonDocument::JsonDocument(const std::filesystem::path& file)
    : json_(JsonNode::parse_file(file)), file_(file.string()) {}

void write_file_atomically(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path tmp =
      file.string() + ".tmp" + std::to_string(static_cast<long long>(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(file.string() + ": cannot write (temporary file " + tmp.string() + ")");
    out << text;
    out.close();
    if (!out) {
      // A full disk or a file-size limit: the old file stays as it was, and no partial copy is left.
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw Error(file.string() + ": write failed (disk full or file too large?); the file is unchanged");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(file.string() + ": cannot rename temporary file: " + ec.message());
  }
}

}  // namespace loupe
