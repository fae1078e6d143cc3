#pragma once
// Typed, path-aware access to JSON documents. Every error names the file and the key path,
// e.g. "scene.json: cameras[1].K: expected 3x3 matrix".
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace loupe {

class JsonNode {
 public:
  JsonNode(const nlohmann::json& value, std::string file, std::string path);

  // Parses a whole file; throws loupe::Error naming the file (and line/column on syntax errors).
  static nlohmann::json parse_file(const std::filesystem::path& file);

  const nlohmann::json& raw() const { return *value_; }
  const std::string& file() const { return file_; }
  // "cameras[1].K" (empty for the root).
  const std::string& path() const { return path_; }

  bool has(const std::string& key) const;
  JsonNode at(const std::string& key) const;  // throws if missing
  std::optional<JsonNode> find(const std::string& key) const;
  JsonNode at(std::size_t index) const;
  std::size_t size() const;  // array length; throws if not an array
  std::vector<JsonNode> items() const;  // array elements
  std::vector<std::string> keys() const;  // object keys; throws if not an object

  std::string as_string() const;
  double as_double() const;
  int as_int() const;
  bool as_bool() const;
  std::vector<double> as_doubles(std::optional<std::size_t> expected_size = std::nullopt) const;
  Eigen::MatrixXd as_matrix(int rows, int cols) const;  // nested rows
  Eigen::Isometry3d as_isometry() const;  // 4x4 rigid transform, checked

  // Convenience: optional keys with a default.
  double get_double(const std::string& key, double fallback) const;
  std::string get_string(const std::string& key, const std::string& fallback) const;

  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string child_path(const std::string& key) const;
  std::string child_path(std::size_t index) const;
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

// Keeps a parsed document alive together with its root node.
class JsonDocument {
 public:
  explicit JsonDocument(const std::filesystem::path& file);
  JsonNode root() const& { return JsonNode(json_, file_, ""); }
  // Nodes point into the document: taking the root of a temporary would dangle.
  JsonNode root() && = delete;

 private:
  nlohmann::json json_;
  std::string file_;
};

// Writes text to `file` atomically (temp file in the same folder, then rename).
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace loupe
