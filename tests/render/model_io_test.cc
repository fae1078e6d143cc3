// Loading and writing models: exact .glb round trips, glTF/STL/OBJ/PLY through both loaders,
// units, transforms, and hostile files that must give a loupe::Error naming the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "render/glb_writer.h"
#include "render/model_io.h"

namespace loupe {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Helpers.

// Unit cube corners: index = x + 2y + 4z.
std::vector<Eigen::Vector3f> cube_corners(float size) {
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 8; ++i) {
    p.emplace_back(size * (i & 1), size * ((i >> 1) & 1), size * ((i >> 2) & 1));
  }
  return p;
}

// Quads counter-clockwise seen from outside.
const int kCubeQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                              {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};

std::vector<std::uint32_t> cube_triangles() {
  std::vector<std::uint32_t> idx;
  for (const auto& q : kCubeQuads)
    idx.insert(idx.end(), {uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]), uint32_t(q[0]),
                           uint32_t(q[2]), uint32_t(q[3])});
  return idx;
}

Part cube_part(const std::string& name, float size, const Eigen::Vector3f& offset) {
  Part part;
  part.name = name;
  for (const auto& p : cube_corners(size)) part.positions.push_back(p + offset);
  part.indices = cube_triangles();
  compute_normals(part, 0.5);
  return part;
}

Model sample_model() {
  Model m;
  m.name = "sample";
  m.parts.push_back(cube_part("block", 2.0f, {0.1f, -0.3f, 0.7f}));
  m.parts.back().color = {0.25f, 0.5f, 0.125f};
  m.parts.push_back(cube_part("peg", 0.3f, {5.0f, 1.0f / 3.0f, -2.0f}));
  m.parts.back().color = {0.9f, 0.1f, 0.3f};
  m.datums.push_back({"hole_centre", Datum::Kind::kPoint, {1.0, 1.0 / 3.0, 2.0}, {0, 0, 0}});
  m.datums.push_back({"hole_axis", Datum::Kind::kAxis, {1.0, 1.0, 2.0}, {0, 0, -1}});
  m.datums.push_back({"edge", Datum::Kind::kSegment, {0.1, -0.3, 0.7}, {2.1, -0.3, 0.7}});
  return m;
}

// Signed volume: positive when the triangles wind counter-clockwise seen from outside.
double signed_volume(const Part& part) {
  double v = 0;
  for (std::size_t t = 0; t < part.indices.size(); t += 3) {
    const Eigen::Vector3d a = part.positions[part.indices[t]].cast<double>();
    const Eigen::Vector3d b = part.positions[part.indices[t + 1]].cast<double>();
    const Eigen::Vector3d c = part.positions[part.indices[t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_bytes(const std::filesystem::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string base64(const std::string& in) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    for (int k = 3; k >= 0; --k) out += kTable[(v >> (6 * k)) & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += i + 1 < in.size() ? kTable[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

template <typename T>
void append_pod(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(v));
}

// A hand-written glTF of a unit cube: positions (float, 96 bytes) then indices (ushort, 72
// bytes), placed by a translated and scaled node with a point datum as its child.
struct GltfFixture {
  json doc;
  std::string bin;
};

GltfFixture cube_gltf() {
  GltfFixture f;
  for (const auto& p : cube_corners(1.0f)) {
    for (int k = 0; k < 3; ++k) append_pod(f.bin, p[k]);
  }
  for (auto i : cube_triangles()) append_pod(f.bin, static_cast<std::uint16_t>(i));
  f.doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes",
       {{{"name", "body"},
         {"mesh", 0},
         {"translation", {10, 0, 0}},
         {"scale", {2, 2, 2}},
         {"children", {1}}},
        {{"name", "tip"},
         {"translation", {1, 1, 1}},
         {"extras", {{"loupe_datum", {{"kind", "point"}, {"point", {1, 1, 1}}}}}}}}},
      {"meshes",
       {{{"name", "cube"}, {"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"buffers", {{{"byteLength", f.bin.size()}, {"uri", "cube.bin"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 96}},
        {{"buffer", 0}, {"byteOffset", 96}, {"byteLength", 72}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 8},
         {"type", "VEC3"},
         {"min", {0, 0, 0}},
         {"max", {1, 1, 1}}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", 36}, {"type", "SCALAR"}}}},
  };
  return f;
}

// Packs JSON and binary chunks into a .glb by the spec, independently of save_glb().
std::string make_glb(const json& doc, const std::string& bin) {
  std::string text = doc.dump();
  while (text.size() % 4 != 0) text += ' ';
  std::string payload = bin;
  while (payload.size() % 4 != 0) payload += '\0';
  std::string out = "glTF";
  append_pod(out, std::uint32_t{2});
  append_pod(out, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + payload.size()));
  append_pod(out, static_cast<std::uint32_t>(text.size()));
  append_pod(out, std::uint32_t{0x4E4F534A});
  out += text;
  append_pod(out, static_cast<std::uint32_t>(payload.size()));
  append_pod(out, std::uint32_t{0x004E4942});
  out += payload;
  return out;
}

// Splits a .glb written by save_glb into its JSON document.
json glb_json(const std::string& glb) {
  std::uint32_t len = 0;
  std::memcpy(&len, glb.data() + 12, 4);
  return json::parse(glb.substr(20, len));
}

class ModelIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("loupe_model_io_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path path(const std::string& name) const { return dir_ / name; }

  // Writes the fixture as .gltf + cube.bin and returns the .gltf path.
  std::filesystem::path write_gltf(const GltfFixture& f, const std::string& name = "cube.gltf") {
    write_bytes(path("cube.bin"), f.bin);
    write_bytes(path(name), f.doc.dump(2));
    return path(name);
  }

  // Loads `file` expecting a loupe::Error; returns its message after checking that it names the
  // file.
  std::string expect_error(const std::filesystem::path& file,
                           const ModelLoadOptions& options = {}) {
    try {
      load_model(file, options);
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_THAT(msg, HasSubstr(file.filename().string()));
      return msg;
    } catch (const std::exception& e) {
      ADD_FAILURE() << file << ": threw a non-loupe exception: " << e.what();
      return e.what();
    }
    ADD_FAILURE() << file << ": loaded without an error";
    return "";
  }

  std::filesystem::path dir_;
};

// ---------------------------------------------------------------------------------------------
// .glb writing and reading back.

TEST_F(ModelIoTest, GlbRoundTripIsExact) {
  const Model model = sample_model();
  save_glb(model, path("sample.glb"));
  const Model back = load_model(path("sample.glb"));
  EXPECT_EQ(back.name, "sample");
  ASSERT_EQ(back.parts.size(), model.parts.size());
  for (std::size_t i = 0; i < model.parts.size(); ++i) {
    const Part& a = model.parts[i];
    const Part& b = back.parts[i];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.positions, a.positions);
    EXPECT_EQ(b.normals, a.normals);
    EXPECT_EQ(b.indices, a.indices);
    EXPECT_EQ(b.color, a.color);
  }
  ASSERT_EQ(back.datums.size(), model.datums.size());
  for (std::size_t i = 0; i < model.datums.size(); ++i) {
    EXPECT_EQ(back.datums[i].name, model.datums[i].name);
    EXPECT_EQ(back.datums[i].kind, model.datums[i].kind);
    EXPECT_EQ(back.datums[i].point, model.datums[i].point);
    EXPECT_EQ(back.datums[i].other, model.datums[i].other);
  }
}

TEST_F(ModelIoTest, GlbIsDeterministicAndAtomic) {
  const Model model = sample_model();
  save_glb(model, path("a.glb"));
  save_glb(model, path("b.glb"));
  save_glb(model, path("a.glb"));  // overwrite in place
  const std::string a = read_bytes(path("a.glb"));
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, read_bytes(path("b.glb")));
  // Only the two files: no temporary left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 2);
  // A model saved from a loaded one gives the same bytes again.
  Model again = load_model(path("a.glb"));
  again.name = model.name;  // the loader names models after the file
  save_glb(again, path("c.glb"));
  EXPECT_EQ(read_bytes(path("c.glb")), a);
}

TEST_F(ModelIoTest, GlbContentFollowsTheSpec) {
  save_glb(sample_model(), path("s.glb"));
  const std::string glb = read_bytes(path("s.glb"));
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  std::uint32_t length = 0;
  std::memcpy(&length, glb.data() + 8, 4);
  EXPECT_EQ(length, glb.size());
  EXPECT_EQ(glb.size() % 4, 0u);
  const json doc = glb_json(glb);
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  ASSERT_EQ(doc["meshes"].size(), 2u);
  const json& prim = doc["meshes"][0]["primitives"][0];
  const json& pos = doc["accessors"][prim["attributes"]["POSITION"].get<int>()];
  EXPECT_EQ(pos["type"], "VEC3");
  EXPECT_EQ(pos["componentType"], 5126);
  EXPECT_EQ(pos["min"], json({0.1f, -0.3f, 0.7f}));
  EXPECT_EQ(pos["max"], json({2.1f, 1.7f, 2.7f}));
  EXPECT_TRUE(prim["attributes"].contains("NORMAL"));
  EXPECT_EQ(doc["accessors"][prim["indices"].get<int>()]["componentType"], 5125);
  const json& mat = doc["materials"][prim["material"].get<int>()];
  EXPECT_EQ(mat["name"], "block");
  EXPECT_EQ(mat["pbrMetallicRoughness"]["baseColorFactor"], json({0.25, 0.5, 0.125, 1.0}));
  // Datum nodes: mesh-less, translated to their point, the datum in the extras.
  const json* axis = nullptr;
  for (const auto& n : doc["nodes"]) {
    if (n["name"] == "hole_axis") axis = &n;
  }
  ASSERT_NE(axis, nullptr);
  EXPECT_FALSE(axis->contains("mesh"));
  EXPECT_EQ((*axis)["translation"], json({1.0, 1.0, 2.0}));
  EXPECT_EQ((*axis)["extras"]["loupe_datum"]["kind"], "axis");
  EXPECT_EQ((*axis)["extras"]["loupe_datum"]["other"], json({0.0, 0.0, -1.0}));
}

TEST_F(ModelIoTest, SaveRefusesInvalidModelsNamingTheFile) {
  Model model = sample_model();
  model.parts[0].indices.push_back(999);
  model.parts[0].indices.push_back(0);
  model.parts[0].indices.push_back(1);
  try {
    save_glb(model, path("bad.glb"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.glb"));
  }
  EXPECT_FALSE(std::filesystem::exists(path("bad.glb")));
  EXPECT_THROW(save_glb(sample_model(), path("no_such_dir") / "x.glb"), Error);
}

// ---------------------------------------------------------------------------------------------
// Units and options.

TEST_F(ModelIoTest, UnitsScalePositionsAndDatums) {
  save_glb(sample_model(), path("s.glb"));
  ModelLoadOptions um;
  um.units = "um";
  const Model m = load_model(path("s.glb"), um);
  EXPECT_NEAR(m.parts[0].positions[0].x(), 0.1e-3, 1e-9);
  EXPECT_NEAR(m.datum("hole_centre").point.z(), 2e-3, 1e-12);
  EXPECT_NEAR(m.datum("edge").other.x(), 2.1e-3, 1e-12);
  EXPECT_EQ(m.datum("hole_axis").other, Eigen::Vector3d(0, 0, -1));  // directions stay unit

  ModelLoadOptions inch;
  inch.units = "in";
  inch.scale_to_mm = 2.0;
  EXPECT_NEAR(load_model(path("s.glb"), inch).datum("hole_centre").point.x(), 50.8, 1e-9);

  EXPECT_DOUBLE_EQ(unit_to_mm("m"), 1000.0);
  EXPECT_DOUBLE_EQ(unit_to_mm("cm"), 10.0);
  ModelLoadOptions bad;
  bad.units = "furlong";
  EXPECT_THAT(expect_error(path("s.glb"), bad), HasSubstr("furlong"));
  bad.units = "mm";
  bad.scale_to_mm = -1;
  EXPECT_THAT(expect_error(path("s.glb"), bad), HasSubstr("scale_to_mm"));
}

// ---------------------------------------------------------------------------------------------
// glTF written by hand: external .bin, data URI, transforms, computed normals.

TEST_F(ModelIoTest, GltfWithExternalBinAppliesNodeTransforms) {
  const Model m = load_model(write_gltf(cube_gltf()));
  ASSERT_EQ(m.parts.size(), 1u);
  EXPECT_EQ(m.parts[0].name, "body");
  EXPECT_EQ(m.triangle_count(), 12u);
  const AlignedBox box = m.bounds();
  EXPECT_EQ(box.min, Eigen::Vector3d(10, 0, 0));
  EXPECT_EQ(box.max, Eigen::Vector3d(12, 2, 2));
  // Normals computed with sharp creases: 3 per corner.
  EXPECT_EQ(m.parts[0].positions.size(), 24u);
  EXPECT_GT(signed_volume(m.parts[0]), 0);
  // The datum is in its parent's frame; its own translation is only for viewers.
  ASSERT_EQ(m.datums.size(), 1u);
  EXPECT_EQ(m.datum("tip").point, Eigen::Vector3d(12, 2, 2));
}

TEST_F(ModelIoTest, GltfWithDataUriAndMirroringKeepsOutwardWinding) {
  GltfFixture f = cube_gltf();
  f.doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(f.bin);
  f.doc["nodes"][0]["scale"] = {-1, 1, 1};
  f.doc["nodes"][0]["translation"] = {0, 0, 0};
  write_bytes(path("mirror.gltf"), f.doc.dump());
  ModelLoadOptions cm;
  cm.units = "cm";
  const Model m = load_model(path("mirror.gltf"), cm);
  EXPECT_EQ(m.bounds().min, Eigen::Vector3d(-10, 0, 0));
  EXPECT_EQ(m.bounds().max, Eigen::Vector3d(0, 10, 10));
  EXPECT_GT(signed_volume(m.parts[0]), 0);
  EXPECT_EQ(m.datum("tip").point, Eigen::Vector3d(-10, 10, 10));
}

TEST_F(ModelIoTest, HandMadeGlbLoads) {
  GltfFixture f = cube_gltf();
  f.doc["buffers"][0].erase("uri");
  write_bytes(path("hand.glb"), make_glb(f.doc, f.bin));
  EXPECT_EQ(load_model(path("hand.glb")).triangle_count(), 12u);
}

// ---------------------------------------------------------------------------------------------
// Assimp formats, written by the test.

void write_stl_ascii(const std::filesystem::path& file, float size) {
  std::ofstream out(file);
  const auto p = cube_corners(size);
  const auto idx = cube_triangles();
  out << "solid cube\n";
  for (std::size_t t = 0; t < idx.size(); t += 3) {
    const Eigen::Vector3f n =
        (p[idx[t + 1]] - p[idx[t]]).cross(p[idx[t + 2]] - p[idx[t]]).normalized();
    out << " facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& v = p[idx[t + k]];
      out << "   vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid cube\n";
}

std::string stl_binary(float size) {
  const auto p = cube_corners(size);
  const auto idx = cube_triangles();
  std::string out(80, ' ');
  append_pod(out, static_cast<std::uint32_t>(idx.size() / 3));
  for (std::size_t t = 0; t < idx.size(); t += 3) {
    const Eigen::Vector3f n =
        (p[idx[t + 1]] - p[idx[t]]).cross(p[idx[t + 2]] - p[idx[t]]).normalized();
    for (int k = 0; k < 3; ++k) append_pod(out, n[k]);
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) append_pod(out, p[idx[t + j]][k]);
    }
    append_pod(out, std::uint16_t{0});
  }
  return out;
}

void write_obj(const std::filesystem::path& file, float size) {
  std::ofstream out(file);
  out << "o cube\n";
  for (const auto& v : cube_corners(size))
    out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& q : kCubeQuads) {
    out << "f " << q[0] + 1 << " " << q[1] + 1 << " " << q[2] + 1 << " " << q[3] + 1 << "\n";
  }
}

void write_ply(const std::filesystem::path& file, float size) {
  std::ofstream out(file);
  out << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
         "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : cube_corners(size)) out << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& q : kCubeQuads)
    out << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
}

void expect_cube(const Model& m, double size, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(m.triangle_count(), 12u);
  const AlignedBox box = m.bounds();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(box.min[k], 0, 1e-9);
    EXPECT_NEAR(box.max[k], size, 1e-6 * size);
  }
  for (const auto& part : m.parts) {
    EXPECT_GT(signed_volume(part), 0);
    for (const auto& n : part.normals) EXPECT_NEAR(n.norm(), 1.0, 1e-5);
  }
}

TEST_F(ModelIoTest, AssimpFormatsLoadTheCube) {
  write_stl_ascii(path("ascii.stl"), 3.0f);
  expect_cube(load_model(path("ascii.stl")), 3.0, "ascii stl");
  write_bytes(path("binary.stl"), stl_binary(3.0f));
  expect_cube(load_model(path("binary.stl")), 3.0, "binary stl");
  write_obj(path("cube.obj"), 3.0f);
  expect_cube(load_model(path("cube.obj")), 3.0, "obj (quads triangulated)");
  write_ply(path("cube.ply"), 3.0f);
  expect_cube(load_model(path("cube.ply")), 3.0, "ply");
  write_bytes(path("UPPER.STL"), stl_binary(3.0f));
  expect_cube(load_model(path("UPPER.STL")), 3.0, "upper-case extension");
}

TEST_F(ModelIoTest, MicrometreStlIsScaledToMillimetres) {
  write_bytes(path("um.stl"), stl_binary(500.0f));  // a 500 um cube
  ModelLoadOptions um;
  um.units = "um";
  expect_cube(load_model(path("um.stl"), um), 0.5, "um stl");
}

// ---------------------------------------------------------------------------------------------
// Hostile files: each gives a loupe::Error naming the file, never a crash or a hang.

TEST_F(ModelIoTest, MissingFile) {
  EXPECT_THAT(expect_error(path("nowhere.glb")), HasSubstr("not found"));
  EXPECT_THAT(expect_error(path("nowhere.stl")), HasSubstr("not found"));
  EXPECT_THAT(expect_error(dir_), HasSubstr("not a regular file"));
}

TEST_F(ModelIoTest, EmptyAndRandomFiles) {
  std::mt19937 rng(1234);
  for (const std::string ext : {".glb", ".gltf", ".stl", ".obj", ".ply", ".3mf", ".off"}) {
    write_bytes(path("empty" + ext), "");
    expect_error(path("empty" + ext));
    for (int trial = 0; trial < 5; ++trial) {
      std::string noise(64 + 397 * trial, '\0');
      for (auto& c : noise) c = static_cast<char>(rng());
      const auto file = path("noise" + std::to_string(trial) + ext);
      write_bytes(file, noise);
      expect_error(file);
    }
  }
}

TEST_F(ModelIoTest, UnknownExtension) {
  write_bytes(path("model.xyzzy"), "this is not a model\n");
  expect_error(path("model.xyzzy"));
}

TEST_F(ModelIoTest, TruncatedGlbAtEveryLength) {
  save_glb(sample_model(), path("full.glb"));
  const std::string glb = read_bytes(path("full.glb"));
  std::uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  const std::size_t bin_start = 20 + json_length;
  // Every byte through the headers, around the chunk boundary and at the end; a stride between.
  std::vector<std::size_t> lengths;
  for (std::size_t len = 0; len < glb.size(); ++len) {
    const bool near_edge =
        len < 40 || (len + 16 > bin_start && len < bin_start + 16) || len + 16 > glb.size();
    if (near_edge || len % 11 == 0) lengths.push_back(len);
  }
  const auto file = path("cut.glb");
  for (const std::size_t len : lengths) {
    write_bytes(file, glb.substr(0, len));
    SCOPED_TRACE("cut at " + std::to_string(len));
    expect_error(file);
  }
}

TEST_F(ModelIoTest, TruncatedGltfJsonAndMalformedJson) {
  const GltfFixture f = cube_gltf();
  write_bytes(path("cube.bin"), f.bin);
  const std::string text = f.doc.dump();
  for (std::size_t len = 0; len < text.size(); len += 7) {
    write_bytes(path("cut.gltf"), text.substr(0, len));
    SCOPED_TRACE("cut at " + std::to_string(len));
    expect_error(path("cut.gltf"));
  }
  write_bytes(path("bad.gltf"), "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [,]}");
  expect_error(path("bad.gltf"));
}

TEST_F(ModelIoTest, AccessorCountBeyondBuffer) {
  for (const std::uint64_t count : {9ull, 1000000000ull, 1ull << 62, ~0ull}) {
    GltfFixture f = cube_gltf();
    f.doc["accessors"][0]["count"] = count;
    const std::string msg = expect_error(write_gltf(f));
    EXPECT_THAT(msg, HasSubstr("accessors[0]")) << count;
  }
  GltfFixture f = cube_gltf();
  f.doc["accessors"][1]["byteOffset"] = 4;  // 36 ushorts from byte 4 overrun the 72-byte view
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("accessors[1]"));
}

TEST_F(ModelIoTest, BufferViewBeyondBuffer) {
  GltfFixture f = cube_gltf();
  f.doc["bufferViews"][1]["byteLength"] = 4000;
  f.doc["accessors"][1]["count"] = 2000;
  expect_error(write_gltf(f));
  // The same in a .glb whose BIN chunk is shorter than the buffer claims.
  GltfFixture g = cube_gltf();
  g.doc["buffers"][0].erase("uri");
  g.doc["buffers"][0]["byteLength"] = 4096;
  write_bytes(path("short.glb"), make_glb(g.doc, g.bin));
  expect_error(path("short.glb"));
}

TEST_F(ModelIoTest, IndexOutOfRange) {
  GltfFixture f = cube_gltf();
  const std::uint16_t bad = 200;
  std::memcpy(&f.bin[96 + 2 * 5], &bad, 2);
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("out of range"));
}

TEST_F(ModelIoTest, NonFinitePosition) {
  GltfFixture f = cube_gltf();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&f.bin[4 * 7], &nan, 4);
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("non-finite"));
}

TEST_F(ModelIoTest, WrongAccessorTypes) {
  GltfFixture f = cube_gltf();
  f.doc["accessors"][0]["componentType"] = 5121;  // bytes as positions
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("component type"));
  f = cube_gltf();
  f.doc["accessors"][1]["type"] = "VEC2";
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("accessor type"));
  f = cube_gltf();
  f.doc["meshes"][0]["primitives"][0]["indices"] = 7;
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("indices"));
  f = cube_gltf();
  f.doc["accessors"][0]["bufferView"] = 5;
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("bufferView"));
}

TEST_F(ModelIoTest, NoMeshes) {
  GltfFixture f = cube_gltf();
  f.doc["nodes"][0].erase("mesh");
  f.doc.erase("meshes");
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("no triangle meshes"));
}

TEST_F(ModelIoTest, NodeCycleAndBadNodes) {
  GltfFixture f = cube_gltf();
  f.doc["nodes"][1]["children"] = {0};
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("nodes["));
  f = cube_gltf();
  f.doc["nodes"][0]["children"] = {42};
  expect_error(write_gltf(f));
  f = cube_gltf();
  f.doc["nodes"][0]["mesh"] = 3;
  expect_error(write_gltf(f));
}

TEST_F(ModelIoTest, DeepNodeChainDoesNotOverflowTheStack) {
  GltfFixture f = cube_gltf();
  const int depth = 10000;
  json nodes = json::array();
  for (int i = 0; i < depth; ++i) {
    nodes.push_back(
        {{"name", "n" + std::to_string(i)}, {"translation", {0.001, 0, 0}}, {"children", {i + 1}}});
  }
  nodes.push_back({{"name", "leaf"}, {"mesh", 0}});
  f.doc["nodes"] = nodes;
  const Model m = load_model(write_gltf(f));
  EXPECT_NEAR(m.bounds().min.x(), 0.001 * depth, 1e-3);
  EXPECT_EQ(m.parts[0].name, "leaf");
}

TEST_F(ModelIoTest, MalformedDatums) {
  const json bad_datums[] = {
      {{"kind", "cone"}, {"point", {0, 0, 0}}},
      {{"kind", "point"}, {"point", {0, 0}}},
      {{"kind", "axis"}, {"point", {0, 0, 0}}},
      {{"kind", "axis"}, {"point", {0, 0, 0}}, {"other", {0, 0, 0}}},
      {{"kind", 3}, {"point", {0, 0, 0}}},
      "not an object",
  };
  for (const auto& d : bad_datums) {
    GltfFixture f = cube_gltf();
    f.doc["nodes"][1]["extras"]["loupe_datum"] = d;
    EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("tip")) << d.dump();
  }
  GltfFixture f = cube_gltf();
  f.doc["nodes"][0]["children"] = {1, 2};
  f.doc["nodes"].push_back(f.doc["nodes"][1]);
  EXPECT_THAT(expect_error(write_gltf(f)), HasSubstr("duplicate"));
}

TEST_F(ModelIoTest, MissingExternalBuffer) {
  GltfFixture f = cube_gltf();
  f.doc["buffers"][0]["uri"] = "gone.bin";
  expect_error(write_gltf(f));
}

TEST_F(ModelIoTest, HostileStlAndPly) {
  // Binary STL claiming a billion facets in a few hundred bytes.
  std::string stl = stl_binary(1.0f);
  const std::uint32_t huge = 1000000000u;
  std::memcpy(&stl[80], &huge, 4);
  write_bytes(path("huge.stl"), stl);
  expect_error(path("huge.stl"));
  // Truncated binary STL.
  write_bytes(path("cut.stl"), stl_binary(1.0f).substr(0, 200));
  expect_error(path("cut.stl"));
  // PLY with a huge vertex count and a face pointing past the vertices.
  write_bytes(path("huge.ply"),
              "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\n"
              "property float y\nproperty float z\nend_header\n0 0 0\n");
  // Refused before Assimp allocates 48 GB for it (an out-of-memory abort under ASan).
  EXPECT_THAT(expect_error(path("huge.ply")), HasSubstr("element 'vertex' claims 4000000000 entries"));
  write_bytes(path("bad_index.ply"),
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
              "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  expect_error(path("bad_index.ply"));
  // OBJ with NaN coordinates and an out-of-range face.
  write_bytes(path("nan.obj"), "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_error(path("nan.obj"));
  write_bytes(path("bad_face.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  expect_error(path("bad_face.obj"));
}

// Found by fuzzing (tests/fuzz/): Assimp never returned on these, or leaked on them.
TEST_F(ModelIoTest, PlyWithoutEndHeaderIsRefusedNotHung) {
  write_bytes(path("cut.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n");
  EXPECT_THAT(expect_error(path("cut.ply")), HasSubstr("without end_header"));
  write_bytes(path("not.ply"), "PLX\nformat ascii 1.0\nend_header\n");
  EXPECT_THAT(expect_error(path("not.ply")), HasSubstr("not a PLY file"));
}

TEST_F(ModelIoTest, PlyFaceWithoutVerticesIsRefusedNotAborted) {
  write_bytes(path("empty_face.ply"),
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
              "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n0\n");
  EXPECT_THAT(expect_error(path("empty_face.ply")), HasSubstr("element 'face' entry 1: list 'vertex_indices' is empty"));
}

// The cube as binary PLY, in either byte order, with a colour per vertex as exporters write it.
std::string binary_ply_cube(float size, bool little_endian) {
  std::string out = std::string("ply\nformat ") + (little_endian ? "binary_little_endian" : "binary_big_endian") +
                    " 1.0\ncomment made by a test\nelement vertex 8\nproperty float x\nproperty float y\n"
                    "property float z\nproperty uchar red\nelement face 6\nproperty list uchar uint "
                    "vertex_indices\nend_header\n";
  const auto put = [&](const void* data, std::size_t n) {
    std::string bytes(static_cast<const char*>(data), n);
    if (!little_endian) std::reverse(bytes.begin(), bytes.end());
    out += bytes;
  };
  for (const auto& v : cube_corners(size)) {
    for (int k = 0; k < 3; ++k) put(&v[k], 4);
    out += '\x80';
  }
  for (const auto& q : kCubeQuads) {
    out += '\x04';
    for (int k = 0; k < 4; ++k) {
      const std::uint32_t index = q[k];
      put(&index, 4);
    }
  }
  return out;
}

TEST_F(ModelIoTest, BinaryPlyLoadsInEitherByteOrder) {
  write_bytes(path("little.ply"), binary_ply_cube(3.0f, true));
  expect_cube(load_model(path("little.ply")), 3.0, "binary little-endian ply");
  write_bytes(path("big.ply"), binary_ply_cube(3.0f, false));
  expect_cube(load_model(path("big.ply")), 3.0, "binary big-endian ply");
}

// The PLY checker (render/ply_check.h) reads header and body as the format defines them, so
// that Assimp only reads files it can read to the end.
TEST_F(ModelIoTest, PlyNotAsTheFormatDefinesIsRefusedBeforeAssimpReadsIt) {
  const std::string cube = binary_ply_cube(1.0f, true);
  const std::size_t body = cube.find("end_header\n") + 11;
  const auto refused = [&](const std::string& name, const std::string& bytes) {
    write_bytes(path(name), bytes);
    return expect_error(path(name));
  };
  // A whole element declared twice: Assimp sized its faces from the first and wrote the second's
  // past them (libFuzzer found the heap corrupted after such a file).
  std::string twice = cube;
  twice.insert(body - 11, "element face 6\nproperty list uchar uint vertex_indices\n");
  twice += cube.substr(body + 8 * 13);
  EXPECT_THAT(refused("twice.ply", twice), HasSubstr("line 11: element 'face' declared twice"));
  // Assimp took a name beginning with a long run of digits for a count and asked for 100 GB.
  EXPECT_THAT(refused("digits.ply", std::string(cube).replace(cube.find("vertex 8"), 6, std::string(90, '9') + "vertex")),
              HasSubstr("line 4: '999"));
  EXPECT_THAT(refused("type.ply", std::string(cube).replace(cube.find("float y"), 7, "folat y")),
              HasSubstr("line 6: unknown type 'folat'"));
  EXPECT_THAT(refused("keyword.ply", std::string(cube).replace(cube.find("property uchar"), 8, "propertH")),
              HasSubstr("line 8: unknown keyword 'propertH'"));
  EXPECT_THAT(refused("float_count.ply", std::string(cube).replace(cube.find("list uchar"), 10, "list float")),
              HasSubstr("count type 'float' is not an integer type"));
  EXPECT_THAT(refused("version.ply", std::string(cube).replace(cube.find("1.0"), 3, "2.0")),
              HasSubstr("version '2.0'"));
  EXPECT_THAT(refused("cut.ply", cube.substr(0, cube.size() - 3)),
              HasSubstr("element 'face' entry 5: the file ends in 'vertex_indices'"));
  std::string long_list = cube;
  long_list[body + 8 * 13] = '\xff';  // the first face claims 255 indices
  EXPECT_THAT(refused("long_list.ply", long_list), HasSubstr("element 'face' entry 0: the file ends"));
  EXPECT_THAT(refused("ascii_words.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n"),
              HasSubstr("element 'vertex' entry 1: 1 words after its last property"));
  EXPECT_THAT(refused("ascii_range.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n"),
              HasSubstr("'300' is not a value of vertex_indices's integer type"));
  EXPECT_THAT(refused("ascii_short.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n0 1 0\n"),
              HasSubstr("element 'face' entry 0: the file ends (1 declared)"));
}

// Real scans, as labs get them: OpenCV's sample PLY files (opencv-doc), ASCII from VCGLIB and
// zipper, with normals, confidence and intensity per vertex.
TEST_F(ModelIoTest, OpenCvSamplePlyFilesLoad) {
  const std::filesystem::path examples = "/usr/share/doc/opencv-doc/examples";
  const std::vector<std::pair<std::string, std::size_t>> files = {
      {"viz/data/bunny.ply", 3851}, {"surface_matching/data/parasaurolophus_6700.ply", 9140}};
  if (!std::filesystem::exists(examples / files[0].first)) GTEST_SKIP() << "opencv-doc is not installed";
  for (const auto& [file, faces] : files) {
    SCOPED_TRACE(file);
    const Model model = load_model(examples / file);
    EXPECT_GT(model.triangle_count(), faces * 9 / 10);
    EXPECT_LE(model.triangle_count(), faces);
  }
}

TEST_F(ModelIoTest, FacesOfNoAreaJoinTheFirstSmoothingGroup) {
  // One triangle and 3000 of no area fanned around its first corner (a damaged file's polygon):
  // they add no normal and make no copies of the corner (before, 3000 copies, built in a pass
  // over every group for every face: 0.23 s for a 229-byte PLY, over libFuzzer's 1 s under ASan).
  Part part;
  part.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  part.indices = {0, 1, 2};
  for (int k = 0; k < 3000; ++k) part.indices.insert(part.indices.end(), {0, 1, 1});
  compute_normals(part, 0.5);
  EXPECT_EQ(part.positions.size(), 3u);
  for (const auto& n : part.normals) EXPECT_NEAR(n.z(), 1.0f, 1e-6f);
}

TEST_F(ModelIoTest, AsciiStlFacetsAreTriangles) {
  write_bytes(path("four.stl"),
              "solid s\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
              "   vertex 0 1 0\n   vertex 1 1 0\n  endloop\n endfacet\nendsolid s\n");
  EXPECT_THAT(expect_error(path("four.stl")), HasSubstr("facet 0: expected 'endloop', found 'vertex'"));
  write_bytes(path("open.stl"), "solid s\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"
                                " facet normal 0 0 1\n");
  EXPECT_THAT(expect_error(path("open.stl")), HasSubstr("facet 0: expected 'vertex', found 'facet'"));
  write_bytes(path("word.stl"), "solid s\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 zero\n");
  EXPECT_THAT(expect_error(path("word.stl")), HasSubstr("'zero' is not a finite number"));
  // Two solids, names with spaces and no endsolid name: all STL as it is written.
  std::ostringstream two;
  for (const char* name : {"first part", "second"}) {
    two << "solid " << name << "\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
        << "   vertex 0 1 0\n  endloop\n endfacet\nendsolid\n";
  }
  write_bytes(path("two.stl"), two.str());
  EXPECT_EQ(load_model(path("two.stl")).triangle_count(), 2u);
  // A binary STL whose 80-byte header begins with "solid", as some exporters write it, is binary.
  std::string stl = stl_binary(2.0f);
  stl.replace(0, 11, "solid cube ");
  write_bytes(path("solid_header.stl"), stl);
  expect_cube(load_model(path("solid_header.stl")), 2.0, "binary stl with a solid header");
}

}  // namespace
}  // namespace loupe
