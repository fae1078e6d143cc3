#include "render/model_io.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/log.h"
#include "core/units.h"
#include "render/ply_check.h"

namespace loupe {
namespace {

// ---------------------------------------------------------------------------------------------
// Shared by both loaders: placing a mesh in the model frame.

// Transforms a part read in node coordinates into the model frame in millimetres, and fills in
// normals when the file has none (or only unusable ones).
void place_part(Part& part, const Eigen::Matrix4d& world_from_node, double factor_to_mm,
                double crease_angle_rad) {
  const Eigen::Matrix3d linear = world_from_node.topLeftCorner<3, 3>();
  const Eigen::Vector3d translation = world_from_node.topRightCorner<3, 1>();
  const bool identity = world_from_node.isIdentity(0.0) && factor_to_mm == 1.0;
  if (!identity) {
    for (auto& p : part.positions) {
      p = ((linear * p.cast<double>() + translation) * factor_to_mm).cast<float>();
    }
  }
  for (const auto& p : part.positions) {
    if (!p.allFinite()) throw Error("part '" + part.name + "': non-finite vertex position");
  }
  bool normals_ok = part.normals.size() == part.positions.size();
  if (normals_ok && !world_from_node.topLeftCorner<3, 3>().isIdentity(0.0)) {
    // Normals go with the inverse transpose so that non-uniform scales keep them perpendicular.
    const Eigen::Matrix3d normal_from = linear.inverse().transpose();
    for (auto& n : part.normals) n = (normal_from * n.cast<double>()).normalized().cast<float>();
  }
  if (normals_ok) {
    for (const auto& n : part.normals) {
      if (!n.allFinite() || n.squaredNorm() < 0.25f) {
        normals_ok = false;
        break;
      }
    }
    if (normals_ok) {
      // Keep exact unit normals bit-for-bit; rescale only those a writer left unnormalised.
      for (auto& n : part.normals) {
        if (std::abs(n.squaredNorm() - 1.0f) > 1e-4f) n.normalize();
      }
    } else {
      LOUPE_LOG(kWarn, "part '" << part.name << "': unusable normals in the file, recomputed");
    }
  }
  // A mirroring transform turns counter-clockwise faces clockwise; swap two corners back.
  if (linear.determinant() < 0) {
    for (std::size_t t = 0; t + 2 < part.indices.size(); t += 3) {
      std::swap(part.indices[t + 1], part.indices[t + 2]);
    }
  }
  if (!normals_ok) compute_normals(part, crease_angle_rad);
}

void check_finite_transform(const Eigen::Matrix4d& m, const std::string& who) {
  if (!m.allFinite()) throw Error(who + ": non-finite transform");
  if (std::abs(m.topLeftCorner<3, 3>().determinant()) < 1e-300) {
    throw Error(who + ": singular transform");
  }
}

// For unnamed meshes: the model (file) name, numbered from the second part on.
std::string fallback_part_name(const Model& model) {
  return model.parts.empty() ? model.name : model.name + "_" + std::to_string(model.parts.size());
}

std::string lowercase(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---------------------------------------------------------------------------------------------
// glTF through tinygltf.

// Images play no part in loupe's geometry; ignoring them keeps broken textures harmless.
bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                  const unsigned char*, int, void*) {
  return true;
}

std::string accessor_name(int index) { return "accessors[" + std::to_string(index) + "]"; }

// A validated, typed window on an accessor's bytes (tinygltf checks too little of this itself).
struct AccessorView {
  const unsigned char* data = nullptr;
  std::size_t stride = 0;
  std::size_t count = 0;
  int component_type = 0;
};

AccessorView view_accessor(const tinygltf::Model& gltf, int index, int type,
                           std::initializer_list<int> component_types, const std::string& what) {
  const std::string who = what + " (" + accessor_name(index) + ")";
  if (index < 0 || static_cast<std::size_t>(index) >= gltf.accessors.size()) {
    throw Error(who + ": accessor index out of range");
  }
  const tinygltf::Accessor& acc = gltf.accessors[index];
  if (acc.sparse.isSparse) throw Error(who + ": sparse accessors are not supported");
  if (acc.type != type) throw Error(who + ": unexpected accessor type " + std::to_string(acc.type));
  if (std::find(component_types.begin(), component_types.end(), acc.componentType) ==
      component_types.end()) {
    throw Error(who + ": unexpected component type " + std::to_string(acc.componentType));
  }
  if (acc.count == 0) throw Error(who + ": accessor count is 0");
  if (acc.bufferView < 0 || static_cast<std::size_t>(acc.bufferView) >= gltf.bufferViews.size()) {
    throw Error(who + ": bufferView index " + std::to_string(acc.bufferView) + " out of range");
  }
  const tinygltf::BufferView& bv = gltf.bufferViews[acc.bufferView];
  const std::string bv_name = "bufferViews[" + std::to_string(acc.bufferView) + "]";
  if (bv.buffer < 0 || static_cast<std::size_t>(bv.buffer) >= gltf.buffers.size()) {
    throw Error(who + ": " + bv_name + ": buffer index " + std::to_string(bv.buffer) +
                " out of range");
  }
  const std::vector<unsigned char>& buffer = gltf.buffers[bv.buffer].data;
  std::size_t bv_end = 0;
  if (__builtin_add_overflow(bv.byteOffset, bv.byteLength, &bv_end) || bv_end > buffer.size()) {
    throw Error(who + ": " + bv_name + " (offset " + std::to_string(bv.byteOffset) + ", length " +
                std::to_string(bv.byteLength) + ") runs past the end of buffer " +
                std::to_string(bv.buffer) + " (" + std::to_string(buffer.size()) + " bytes)");
  }
  const std::size_t element =
      static_cast<std::size_t>(tinygltf::GetComponentSizeInBytes(acc.componentType)) *
      static_cast<std::size_t>(tinygltf::GetNumComponentsInType(acc.type));
  const std::size_t stride = bv.byteStride != 0 ? bv.byteStride : element;
  if (stride < element) throw Error(who + ": " + bv_name + ": byteStride smaller than an element");
  // Last byte needed: offset + (count - 1) * stride + element, all overflow-checked because
  // count comes straight from the file.
  std::size_t span = 0;
  std::size_t end = 0;
  if (__builtin_mul_overflow(acc.count - 1, stride, &span) ||
      __builtin_add_overflow(span, element, &span) ||
      __builtin_add_overflow(span, acc.byteOffset, &end) || end > bv.byteLength) {
    throw Error(who + ": count " + std::to_string(acc.count) + " at offset " +
                std::to_string(acc.byteOffset) + " needs more than the " +
                std::to_string(bv.byteLength) + " bytes of " + bv_name);
  }
  return {buffer.data() + bv.byteOffset + acc.byteOffset, stride, acc.count, acc.componentType};
}

std::vector<Eigen::Vector3f> read_vec3(const AccessorView& view) {
  std::vector<Eigen::Vector3f> out(view.count);
  for (std::size_t i = 0; i < view.count; ++i) {
    float v[3];
    std::memcpy(v, view.data + i * view.stride, sizeof(v));
    out[i] = Eigen::Vector3f(v[0], v[1], v[2]);
  }
  return out;
}

std::vector<std::uint32_t> read_indices(const AccessorView& view) {
  std::vector<std::uint32_t> out(view.count);
  for (std::size_t i = 0; i < view.count; ++i) {
    const unsigned char* p = view.data + i * view.stride;
    switch (view.component_type) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        out[i] = *p;
        break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t v;
        std::memcpy(&v, p, sizeof(v));
        out[i] = v;
        break;
      }
      default:
        std::memcpy(&out[i], p, sizeof(out[i]));
        break;
    }
  }
  return out;
}

// Turns strips and fans into a plain triangle list.
std::vector<std::uint32_t> to_triangle_list(const std::vector<std::uint32_t>& in, int mode) {
  if (mode == TINYGLTF_MODE_TRIANGLES || mode == -1) return in;
  std::vector<std::uint32_t> out;
  for (std::size_t i = 2; i < in.size(); ++i) {
    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      // Every other triangle of a strip is wound the other way.
      if (i % 2 == 0) {
        out.insert(out.end(), {in[i - 2], in[i - 1], in[i]});
      } else {
        out.insert(out.end(), {in[i - 1], in[i - 2], in[i]});
      }
    } else {
      out.insert(out.end(), {in[0], in[i - 1], in[i]});
    }
  }
  return out;
}

Eigen::Matrix4d node_from_child(const tinygltf::Node& node, const std::string& who) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) throw Error(who + ": matrix must have 16 numbers");
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = node.matrix[i];  // column-major
  } else {
    Eigen::Affine3d t = Eigen::Affine3d::Identity();
    if (!node.translation.empty()) {
      if (node.translation.size() != 3) throw Error(who + ": translation must have 3 numbers");
      t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
    }
    if (!node.rotation.empty()) {
      if (node.rotation.size() != 4) throw Error(who + ": rotation must have 4 numbers");
      // glTF stores quaternions as x, y, z, w.
      Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
      if (!(q.norm() > 1e-12)) throw Error(who + ": zero or non-finite rotation quaternion");
      t.rotate(q.normalized());
    }
    if (!node.scale.empty()) {
      if (node.scale.size() != 3) throw Error(who + ": scale must have 3 numbers");
      t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
    }
    m = t.matrix();
  }
  check_finite_transform(m, who);
  return m;
}

class GltfReader {
 public:
  GltfReader(const tinygltf::Model& gltf, Model& model, const ModelLoadOptions& options)
      : gltf_(gltf),
        model_(model),
        factor_(options.factor_to_mm()),
        crease_rad_(deg_to_rad(options.crease_angle_deg)) {}

  void read() {
    std::vector<int> roots;
    if (!gltf_.scenes.empty()) {
      const int s = gltf_.defaultScene >= 0 &&
                            static_cast<std::size_t>(gltf_.defaultScene) < gltf_.scenes.size()
                        ? gltf_.defaultScene
                        : 0;
      roots = gltf_.scenes[s].nodes;
    } else {
      // No scene: every node that is nobody's child is a root.
      std::vector<bool> is_child(gltf_.nodes.size(), false);
      for (const auto& n : gltf_.nodes) {
        for (int c : n.children) {
          if (c >= 0 && static_cast<std::size_t>(c) < is_child.size()) is_child[c] = true;
        }
      }
      for (std::size_t i = 0; i < gltf_.nodes.size(); ++i) {
        if (!is_child[i]) roots.push_back(static_cast<int>(i));
      }
    }
    if (gltf_.nodes.empty()) {
      // Meshes without nodes: nothing places them, so they sit at the origin.
      for (std::size_t m = 0; m < gltf_.meshes.size(); ++m) {
        add_mesh(static_cast<int>(m), "", Eigen::Matrix4d::Identity());
      }
      return;
    }
    walk(roots);
  }

 private:
  // Depth-first over the node forest with an explicit stack (a hostile file may nest deeply);
  // a node reached twice means a cycle or a shared node, both invalid in glTF.
  void walk(const std::vector<int>& roots) {
    std::vector<bool> seen(gltf_.nodes.size(), false);
    std::vector<std::pair<int, Eigen::Matrix4d>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
      stack.emplace_back(*it, Eigen::Matrix4d::Identity());
    }
    while (!stack.empty()) {
      const auto [index, world_from_parent] = stack.back();
      stack.pop_back();
      const std::string who = "nodes[" + std::to_string(index) + "]";
      if (index < 0 || static_cast<std::size_t>(index) >= gltf_.nodes.size()) {
        throw Error(who + ": node index out of range");
      }
      if (seen[index]) throw Error(who + ": node reached twice (cycle or shared node)");
      seen[index] = true;
      const tinygltf::Node& node = gltf_.nodes[index];
      const Eigen::Matrix4d world_from_node = world_from_parent * node_from_child(node, who);
      if (node.mesh >= 0) {
        add_mesh(node.mesh, node.name, world_from_node);
      } else {
        add_datum(node, who, world_from_parent);
      }
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) {
        stack.emplace_back(*it, world_from_node);
      }
    }
  }

  void add_mesh(int mesh_index, const std::string& node_name, const Eigen::Matrix4d& world) {
    const std::string who = "meshes[" + std::to_string(mesh_index) + "]";
    if (static_cast<std::size_t>(mesh_index) >= gltf_.meshes.size()) {
      throw Error(who + ": mesh index out of range");
    }
    const tinygltf::Mesh& mesh = gltf_.meshes[mesh_index];
    std::string base = !node_name.empty() ? node_name : mesh.name;
    if (base.empty()) base = fallback_part_name(model_);
    for (std::size_t k = 0; k < mesh.primitives.size(); ++k) {
      const std::string name = k == 0 ? base : base + "#" + std::to_string(k);
      const std::string pwho = who + ".primitives[" + std::to_string(k) + "] ('" + name + "')";
      Part part;
      part.name = name;
      if (!read_primitive(mesh.primitives[k], pwho, part)) continue;
      place_part(part, world, factor_, crease_rad_);
      model_.parts.push_back(std::move(part));
    }
  }

  // Returns false for primitives that hold no triangles (points, lines).
  bool read_primitive(const tinygltf::Primitive& prim, const std::string& who, Part& part) {
    if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES &&
        prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP && prim.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      LOUPE_LOG(kInfo, who << ": skipping a primitive of mode " << prim.mode << " (no triangles)");
      return false;
    }
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) throw Error(who + ": no POSITION attribute");
    part.positions = read_vec3(view_accessor(gltf_, pos->second, TINYGLTF_TYPE_VEC3,
                                             {TINYGLTF_COMPONENT_TYPE_FLOAT}, who + ".POSITION"));
    for (std::size_t i = 0; i < part.positions.size(); ++i) {
      if (!part.positions[i].allFinite()) {
        throw Error(who + ": non-finite POSITION at vertex " + std::to_string(i));
      }
    }
    const auto nrm = prim.attributes.find("NORMAL");
    if (nrm != prim.attributes.end()) {
      part.normals = read_vec3(view_accessor(gltf_, nrm->second, TINYGLTF_TYPE_VEC3,
                                             {TINYGLTF_COMPONENT_TYPE_FLOAT}, who + ".NORMAL"));
      if (part.normals.size() != part.positions.size()) {
        throw Error(who + ": NORMAL and POSITION counts differ");
      }
    }
    std::vector<std::uint32_t> indices;
    if (prim.indices >= 0) {
      indices = read_indices(view_accessor(
          gltf_, prim.indices, TINYGLTF_TYPE_SCALAR,
          {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
           TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
          who + ".indices"));
    } else {
      indices.resize(part.positions.size());
      for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<std::uint32_t>(i);
    }
    for (std::size_t i = 0; i < indices.size(); ++i) {
      if (indices[i] >= part.positions.size()) {
        throw Error(who + ": index " + std::to_string(indices[i]) + " at position " +
                    std::to_string(i) + " is out of range (" +
                    std::to_string(part.positions.size()) + " vertices)");
      }
    }
    part.indices = to_triangle_list(indices, prim.mode);
    if (part.indices.size() % 3 != 0) throw Error(who + ": index count is not a multiple of 3");
    if (part.indices.empty()) return false;
    if (prim.material >= 0) {
      if (static_cast<std::size_t>(prim.material) >= gltf_.materials.size()) {
        throw Error(who + ": material index out of range");
      }
      const auto& factor = gltf_.materials[prim.material].pbrMetallicRoughness.baseColorFactor;
      if (factor.size() >= 3) {
        part.color = Eigen::Vector3f(static_cast<float>(factor[0]), static_cast<float>(factor[1]),
                                     static_cast<float>(factor[2]));
        if (!part.color.allFinite()) throw Error(who + ": non-finite baseColorFactor");
      }
    }
    return true;
  }

  static Eigen::Vector3d datum_vec3(const tinygltf::Value& d, const char* key,
                                    const std::string& who) {
    const tinygltf::Value& v = d.Get(key);
    if (!v.IsArray() || v.ArrayLen() != 3) {
      throw Error(who + ": " + key + " must be an array of 3 numbers");
    }
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      if (!v.Get(i).IsNumber()) throw Error(who + ": " + key + " must be an array of 3 numbers");
      out[i] = v.Get(i).GetNumberAsDouble();
    }
    if (!out.allFinite()) throw Error(who + ": " + key + " is not finite");
    return out;
  }

  void add_datum(const tinygltf::Node& node, const std::string& node_who,
                 const Eigen::Matrix4d& world_from_parent) {
    if (!node.extras.IsObject() || !node.extras.Has(kDatumExtrasKey)) return;
    const std::string who = node_who + " ('" + node.name + "'): extras." + kDatumExtrasKey;
    const tinygltf::Value& d = node.extras.Get(kDatumExtrasKey);
    if (!d.IsObject()) throw Error(who + ": expected an object");
    if (node.name.empty()) throw Error(who + ": a datum node needs a name");
    if (model_.find_datum(node.name) != nullptr) {
      throw Error(who + ": duplicate datum name '" + node.name + "'");
    }
    const tinygltf::Value& kind_value = d.Get("kind");
    if (!kind_value.IsString()) throw Error(who + ": kind must be a string");
    const auto kind = datum_kind_from_string(kind_value.Get<std::string>());
    if (!kind) throw Error(who + ": unknown kind '" + kind_value.Get<std::string>() + "'");
    Datum datum;
    datum.name = node.name;
    datum.kind = *kind;
    const Eigen::Matrix3d linear = world_from_parent.topLeftCorner<3, 3>();
    const Eigen::Vector3d translation = world_from_parent.topRightCorner<3, 1>();
    datum.point = (linear * datum_vec3(d, "point", who) + translation) * factor_;
    if (datum.kind == Datum::Kind::kAxis) {
      const Eigen::Vector3d dir = linear * datum_vec3(d, "other", who);
      if (!(dir.norm() > 0)) throw Error(who + ": axis direction is zero");
      datum.other = dir.normalized();
    } else if (datum.kind == Datum::Kind::kSegment) {
      datum.other = (linear * datum_vec3(d, "other", who) + translation) * factor_;
    } else if (d.Has("other")) {
      datum.other = datum_vec3(d, "other", who);
    }
    model_.datums.push_back(std::move(datum));
  }

  const tinygltf::Model& gltf_;
  Model& model_;
  double factor_;
  double crease_rad_;
};

void load_gltf(const std::filesystem::path& file, bool binary, const ModelLoadOptions& options,
               Model& model) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&ignore_image, nullptr);
  tinygltf::Model gltf;
  std::string err;
  std::string warn;
  const bool ok = binary ? loader.LoadBinaryFromFile(&gltf, &err, &warn, file.string())
                         : loader.LoadASCIIFromFile(&gltf, &err, &warn, file.string());
  if (!warn.empty()) LOUPE_LOG(kDebug, file.string() << ": tinygltf: " << warn);
  if (!ok || !err.empty()) {
    if (err.empty()) err = "unreadable glTF";
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    throw Error(std::string(binary ? "invalid glTF binary: " : "invalid glTF: ") + err);
  }
  GltfReader(gltf, model, options).read();
}

// ---------------------------------------------------------------------------------------------
// Everything else through Assimp.

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) out(r, c) = m[r][c];
  }
  return out;
}

Eigen::Vector3f to_eigen(const aiVector3D& v) { return {v.x, v.y, v.z}; }

// The material's base colour, falling back to the diffuse colour; nullopt when the file gives
// none (Assimp's own stand-in "DefaultMaterial" does not count).
std::optional<Eigen::Vector3f> material_color(const aiScene& scene, unsigned index) {
  if (index >= scene.mNumMaterials || scene.mMaterials[index] == nullptr) return std::nullopt;
  const aiMaterial& mat = *scene.mMaterials[index];
  aiString name;
  if (mat.Get(AI_MATKEY_NAME, name) == aiReturn_SUCCESS &&
      std::strcmp(name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0) {
    return std::nullopt;
  }
  aiColor4D c;
  if (mat.Get(AI_MATKEY_BASE_COLOR, c) == aiReturn_SUCCESS ||
      mat.Get(AI_MATKEY_COLOR_DIFFUSE, c) == aiReturn_SUCCESS) {
    Eigen::Vector3f rgb(c.r, c.g, c.b);
    if (rgb.allFinite()) return rgb;
  }
  return std::nullopt;
}

// Assimp 5.2's ASCII STL reader leaks the mesh it was building when it gives up on a file (a
// facet of four vertices, a word where a number belongs): an ASCII STL is checked against the
// grammar here first, so that Assimp only reads files it reads to the end.
//   solid NAME  { facet normal N N N  outer loop  (vertex X Y Z){3}  endloop  endfacet }  endsolid NAME
// (several solids may follow each other; a name is the words up to the first facet, or after
// endsolid up to the next solid, as Assimp skips them). A binary STL, whose 80-byte header may
// also begin with "solid", is told apart by its size: 84 bytes plus 50 per triangle.
class AsciiStlChecker {
 public:
  explicit AsciiStlChecker(const std::string& text) : text_(text) {}

  void check() {
    expect("solid");
    std::string word;
    bool inside_solid = true, naming = true;  // naming: the words right after "solid"
    while (next(word)) {
      if (!inside_solid) {
        // After "endsolid": its name, then perhaps another solid.
        if (word == "solid") inside_solid = naming = true;
        continue;
      }
      if (word == "endsolid") {
        inside_solid = false;
        continue;
      }
      if (word != "facet") {
        if (naming) continue;  // a word of the solid's name
        refuse("expected 'facet' or 'endsolid', found '" + word + "'");
      }
      naming = false;
      expect("normal");
      numbers(3);
      expect("outer");
      expect("loop");
      for (int v = 0; v < 3; ++v) {
        expect("vertex");
        numbers(3);
      }
      expect("endloop");
      expect("endfacet");
      ++facet_;
    }
  }

 private:
  bool next(std::string& word) {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    word.assign(text_, begin, pos_ - begin);
    return pos_ > begin;
  }
  void expect(const char* keyword) {
    std::string word;
    if (!next(word)) refuse(std::string("ends where '") + keyword + "' belongs");
    if (word != keyword) refuse(std::string("expected '") + keyword + "', found '" + word + "'");
  }
  void numbers(int count) {
    std::string word;
    for (int k = 0; k < count; ++k) {
      if (!next(word)) refuse("ends where a number belongs");
      char* end = nullptr;
      const double value = std::strtod(word.c_str(), &end);
      if (end != word.c_str() + word.size() || !std::isfinite(value)) {
        refuse("'" + word + "' is not a finite number");
      }
    }
  }
  [[noreturn]] void refuse(const std::string& why) const {
    throw Error("ASCII STL, facet " + std::to_string(facet_) + ": " + why);
  }

  const std::string& text_;
  std::size_t pos_ = 0;
  int facet_ = 0;
};

void check_ascii_stl(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.compare(0, 5, "solid") != 0) return;
  if (text.size() >= 84) {
    std::uint32_t triangles = 0;
    std::memcpy(&triangles, text.data() + 80, sizeof triangles);
    if (text.size() == 84 + 50 * static_cast<std::uint64_t>(triangles)) return;
  }
  AsciiStlChecker(text).check();
}

// Every face has indices, all within its mesh's vertices; each mesh's primitive types are set
// from its faces (1 index: point, 2: line, 3: triangle, more: polygon), as the post-processing
// steps trust them. The scene is the importer's own, before any step has run.
void check_faces_and_set_primitive_types(const aiScene& scene_in) {
  aiScene& scene = const_cast<aiScene&>(scene_in);
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    if (scene.mMeshes == nullptr || scene.mMeshes[m] == nullptr) throw Error("mesh " + std::to_string(m) + " missing");
    aiMesh& mesh = *scene.mMeshes[m];
    unsigned types = 0;
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices == 0 || face.mIndices == nullptr) {
        throw Error("mesh " + std::to_string(m) + ": face " + std::to_string(f) + " has no vertices");
      }
      for (unsigned i = 0; i < face.mNumIndices; ++i) {
        if (face.mIndices[i] >= mesh.mNumVertices) {
          throw Error("mesh " + std::to_string(m) + ": face " + std::to_string(f) + " refers to vertex " +
                      std::to_string(face.mIndices[i]) + " of " + std::to_string(mesh.mNumVertices));
        }
      }
      types |= face.mNumIndices == 1   ? aiPrimitiveType_POINT
               : face.mNumIndices == 2 ? aiPrimitiveType_LINE
               : face.mNumIndices == 3 ? aiPrimitiveType_TRIANGLE
                                       : aiPrimitiveType_POLYGON;
    }
    mesh.mPrimitiveTypes = types;
  }
}

void load_with_assimp(const std::filesystem::path& file, const ModelLoadOptions& options,
                      Model& model) {
  const std::string ext = lowercase(file.extension().string());
  if (ext == ".ply") check_ply_file(file);
  if (ext == ".stl") check_ascii_stl(file);
  Assimp::Importer importer;
  // Points and lines carry no surface: drop them instead of making empty parts.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Read first, check the faces, then post-process: Assimp's triangulation aborts the process
  // (an ai_assert) on a mesh whose primitive types do not match its faces, which a damaged file
  // gives (a PLY whose vertex properties do not match its binary data, say).
  if (importer.ReadFile(file.string(), 0) == nullptr) {
    throw Error(std::string("cannot import: ") + importer.GetErrorString());
  }
  check_faces_and_set_primitive_types(*importer.GetScene());
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ApplyPostProcessing(flags);
  if (scene == nullptr) throw Error(std::string("cannot import: ") + importer.GetErrorString());
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mRootNode == nullptr) {
    throw Error("incomplete scene (no geometry imported)");
  }
  const double factor = options.factor_to_mm();
  const double crease = deg_to_rad(options.crease_angle_deg);
  std::vector<std::pair<const aiNode*, Eigen::Matrix4d>> stack;
  stack.emplace_back(scene->mRootNode, Eigen::Matrix4d::Identity());
  while (!stack.empty()) {
    const auto [node, world_from_parent] = stack.back();
    stack.pop_back();
    const std::string node_name = node->mName.C_Str();
    const Eigen::Matrix4d world = world_from_parent * to_eigen(node->mTransformation);
    check_finite_transform(world, "node '" + node_name + "'");
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const unsigned mi = node->mMeshes[k];
      if (mi >= scene->mNumMeshes || scene->mMeshes[mi] == nullptr) {
        throw Error("node '" + node_name + "': mesh index out of range");
      }
      const aiMesh& mesh = *scene->mMeshes[mi];
      if ((mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) continue;
      Part part;
      part.name = mesh.mName.length > 0 ? mesh.mName.C_Str() : node_name;
      if (part.name.empty()) part.name = fallback_part_name(model);
      part.positions.reserve(mesh.mNumVertices);
      for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
        part.positions.push_back(to_eigen(mesh.mVertices[v]));
      }
      if (mesh.HasNormals()) {
        part.normals.reserve(mesh.mNumVertices);
        for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
          part.normals.push_back(to_eigen(mesh.mNormals[v]));
        }
      }
      part.indices.reserve(3 * static_cast<std::size_t>(mesh.mNumFaces));
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (unsigned j = 0; j < 3; ++j) {
          if (face.mIndices[j] >= mesh.mNumVertices) {
            throw Error("mesh '" + part.name + "': face " + std::to_string(f) +
                        " has an index out of range");
          }
          part.indices.push_back(face.mIndices[j]);
        }
      }
      if (part.indices.empty()) continue;
      if (auto color = material_color(*scene, mesh.mMaterialIndex)) part.color = *color;
      place_part(part, world, factor, crease);
      model.parts.push_back(std::move(part));
    }
    for (unsigned c = node->mNumChildren; c-- > 0;) {
      if (node->mChildren[c] != nullptr) stack.emplace_back(node->mChildren[c], world);
    }
  }
}

}  // namespace

double unit_to_mm(const std::string& units) {
  if (units == "mm") return 1.0;
  if (units == "um") return 1e-3;
  if (units == "cm") return 10.0;
  if (units == "m") return 1000.0;
  if (units == "in") return 25.4;
  throw Error("unknown length unit '" + units + "' (expected mm, um, cm, m or in)");
}

void ModelLoadOptions::check() const {
  unit_to_mm(units);
  if (!std::isfinite(scale_to_mm) || scale_to_mm <= 0) {
    throw Error("model load options: scale_to_mm must be positive and finite");
  }
  if (!std::isfinite(crease_angle_deg) || crease_angle_deg < 0) {
    throw Error("model load options: crease_angle_deg must be non-negative and finite");
  }
}

double ModelLoadOptions::factor_to_mm() const { return scale_to_mm * unit_to_mm(units); }

Model load_model(const std::filesystem::path& file, const ModelLoadOptions& options) {
  const std::string where = file.string();
  try {
    options.check();
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) throw Error("file not found");
    if (!std::filesystem::is_regular_file(file, ec)) throw Error("not a regular file");
    Model model;
    model.name = file.stem().string();
    const std::string ext = lowercase(file.extension().string());
    if (ext == ".gltf" || ext == ".glb") {
      load_gltf(file, ext == ".glb", options, model);
    } else {
      load_with_assimp(file, options, model);
    }
    if (model.triangle_count() == 0) throw Error("contains no triangle meshes");
    model.validate();
    return model;
  } catch (const Error& e) {
    throw with_context(where, e);
  } catch (const std::exception& e) {
    // bad_alloc and friends from the parsers: still name the file.
    throw Error(where + ": " + e.what());
  }
}

}  // namespace loupe
