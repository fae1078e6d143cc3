#include "render/glb_writer.h"

#include <tiny_gltf.h>

#include <cstring>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/json_reader.h"
#include "render/model_io.h"

namespace loupe {
namespace {

// Appends raw bytes to the single binary buffer and returns the index of a bufferView over them.
int add_view(tinygltf::Model& gltf, const void* data, std::size_t bytes, int target) {
  auto& buffer = gltf.buffers[0].data;
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buffer.insert(buffer.end(), p, p + bytes);
  // Every element here is 4-byte sized, so views stay aligned without padding.
  gltf.bufferViews.push_back(std::move(view));
  return static_cast<int>(gltf.bufferViews.size()) - 1;
}

int add_accessor(tinygltf::Model& gltf, int view, int component_type, int type, std::size_t count) {
  tinygltf::Accessor acc;
  acc.bufferView = view;
  acc.byteOffset = 0;
  acc.componentType = component_type;
  acc.type = type;
  acc.count = count;
  gltf.accessors.push_back(std::move(acc));
  return static_cast<int>(gltf.accessors.size()) - 1;
}

tinygltf::Value vec3_value(const Eigen::Vector3d& v) {
  return tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(v.x()), tinygltf::Value(v.y()),
                                                tinygltf::Value(v.z())});
}

void add_part(tinygltf::Model& gltf, const Part& part) {
  const std::size_t n = part.positions.size();
  // Eigen::Vector3f is three packed floats, so the vectors can be copied as they are.
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
  const int pos_view = add_view(gltf, part.positions.data(), n * sizeof(Eigen::Vector3f),
                                TINYGLTF_TARGET_ARRAY_BUFFER);
  const int nrm_view = add_view(gltf, part.normals.data(), n * sizeof(Eigen::Vector3f),
                                TINYGLTF_TARGET_ARRAY_BUFFER);
  const int idx_view =
      add_view(gltf, part.indices.data(), part.indices.size() * sizeof(std::uint32_t),
               TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);

  const int pos =
      add_accessor(gltf, pos_view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  Eigen::Vector3f lo = part.positions[0];
  Eigen::Vector3f hi = part.positions[0];
  for (const auto& p : part.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  gltf.accessors[pos].minValues = {lo.x(), lo.y(), lo.z()};
  gltf.accessors[pos].maxValues = {hi.x(), hi.y(), hi.z()};
  const int nrm =
      add_accessor(gltf, nrm_view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  const int idx = add_accessor(gltf, idx_view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                               TINYGLTF_TYPE_SCALAR, part.indices.size());

  tinygltf::Material material;
  material.name = part.name;
  material.pbrMetallicRoughness.baseColorFactor = {part.color.x(), part.color.y(), part.color.z(),
                                                   1.0};
  // Machined parts under a microscope look dielectric-ish; glTF's default is fully metallic.
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.5;
  gltf.materials.push_back(std::move(material));

  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = pos;
  prim.attributes["NORMAL"] = nrm;
  prim.indices = idx;
  prim.material = static_cast<int>(gltf.materials.size()) - 1;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = part.name;
  mesh.primitives.push_back(std::move(prim));
  gltf.meshes.push_back(std::move(mesh));

  tinygltf::Node node;
  node.name = part.name;
  node.mesh = static_cast<int>(gltf.meshes.size()) - 1;
  gltf.nodes.push_back(std::move(node));
}

void add_datum(tinygltf::Model& gltf, const Datum& datum) {
  tinygltf::Value::Object d;
  d["kind"] = tinygltf::Value(std::string(to_string(datum.kind)));
  d["point"] = vec3_value(datum.point);
  d["other"] = vec3_value(datum.other);
  tinygltf::Value::Object extras;
  extras[kDatumExtrasKey] = tinygltf::Value(std::move(d));

  tinygltf::Node node;
  node.name = datum.name;
  // Only for other viewers: loupe reads the datum from the extras.
  node.translation = {datum.point.x(), datum.point.y(), datum.point.z()};
  node.extras = tinygltf::Value(std::move(extras));
  gltf.nodes.push_back(std::move(node));
}

std::string to_glb(const Model& model) {
  tinygltf::Model gltf;
  gltf.asset.version = "2.0";
  gltf.asset.generator = "loupe";
  gltf.asset.extras = tinygltf::Value(
      tinygltf::Value::Object{{"loupe_length_unit", tinygltf::Value(std::string("mm"))}});
  gltf.buffers.emplace_back();
  for (const auto& part : model.parts) {
    if (part.indices.empty()) throw Error("part '" + part.name + "' has no triangles");
    add_part(gltf, part);
  }
  for (const auto& datum : model.datums) {
    if (!datum.point.allFinite() || !datum.other.allFinite()) {
      throw Error("datum '" + datum.name + "' is not finite");
    }
    add_datum(gltf, datum);
  }
  if (gltf.buffers[0].data.size() > std::numeric_limits<std::uint32_t>::max() / 2) {
    throw Error("model too large for a .glb file");
  }
  tinygltf::Scene scene;
  scene.name = model.name;
  for (std::size_t i = 0; i < gltf.nodes.size(); ++i) scene.nodes.push_back(static_cast<int>(i));
  gltf.scenes.push_back(std::move(scene));
  gltf.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&gltf, out, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    throw Error("tinygltf could not serialise the model");
  }
  return std::move(out).str();
}

}  // namespace

void save_glb(const Model& model, const std::filesystem::path& file) {
  try {
    model.validate();
    write_file_atomically(file, to_glb(model));
  } catch (const Error& e) {
    throw with_context(file.string(), e);
  }
}

}  // namespace loupe
