// Loading a ~100k-triangle model: our .glb path (tinygltf + validation) against the same mesh as
// binary STL through Assimp, plus writing the .glb. The model is generated once into a temp dir.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/units.h"
#include "render/glb_writer.h"
#include "render/model.h"
#include "render/model_io.h"

namespace loupe {
namespace {

// A UV sphere of radius 1 mm: 2 * slices * (stacks - 1) triangles.
Model make_sphere(int slices, int stacks) {
  Part part;
  part.name = "sphere";
  for (int i = 0; i <= stacks; ++i) {
    const double theta = kPi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double phi = 2 * kPi * j / slices;
      const Eigen::Vector3f n(static_cast<float>(std::sin(theta) * std::cos(phi)),
                              static_cast<float>(std::sin(theta) * std::sin(phi)),
                              static_cast<float>(std::cos(theta)));
      part.positions.push_back(n);
      part.normals.push_back(n);
    }
  }
  auto at = [slices](int i, int j) { return static_cast<std::uint32_t>(i * slices + j % slices); };
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      // Skip the degenerate halves of the quads at the poles.
      if (i > 0) part.indices.insert(part.indices.end(), {at(i, j), at(i + 1, j), at(i, j + 1)});
      if (i + 1 < stacks) {
        part.indices.insert(part.indices.end(), {at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)});
      }
    }
  }
  Model model;
  model.name = "sphere";
  model.parts.push_back(std::move(part));
  model.datums.push_back({"centre", Datum::Kind::kPoint, {0, 0, 0}, {0, 0, 0}});
  return model;
}

template <typename T>
void put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(v));
}

void write_binary_stl(const Model& model, const std::filesystem::path& file) {
  std::ofstream out(file, std::ios::binary);
  const std::string header(80, ' ');
  out.write(header.data(), 80);
  put(out, static_cast<std::uint32_t>(model.triangle_count()));
  for (const auto& part : model.parts) {
    for (std::size_t t = 0; t < part.indices.size(); t += 3) {
      const auto& a = part.positions[part.indices[t]];
      const auto& b = part.positions[part.indices[t + 1]];
      const auto& c = part.positions[part.indices[t + 2]];
      const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
      for (const Eigen::Vector3f* v : {&n, &a, &b, &c}) {
        for (int k = 0; k < 3; ++k) put(out, (*v)[k]);
      }
      put(out, std::uint16_t{0});
    }
  }
}

// Generated once for all benchmarks, removed at exit.
struct Fixture {
  std::filesystem::path dir;
  Model model;
  Fixture() : model(make_sphere(250, 201)) {
    dir = std::filesystem::temp_directory_path() /
          ("loupe_model_loading_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    save_glb(model, dir / "sphere.glb");
    write_binary_stl(model, dir / "sphere.stl");
  }
  ~Fixture() { std::filesystem::remove_all(dir); }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void report(benchmark::State& state, std::size_t triangles, const std::filesystem::path& file) {
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["triangles/s"] = benchmark::Counter(static_cast<double>(triangles),
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] =
      benchmark::Counter(static_cast<double>(std::filesystem::file_size(file)) / 1e6,
                         benchmark::Counter::kIsIterationInvariantRate);
}

// The same model as .glb (tinygltf) and as binary STL (assimp).
void BM_Load(benchmark::State& state, const char* file_name) {
  const auto file = fixture().dir / file_name;
  std::size_t triangles = 0;
  for (auto _ : state) {
    Model m = load_model(file);
    triangles = m.triangle_count();
    benchmark::DoNotOptimize(m);
  }
  report(state, triangles, file);
}
BENCHMARK_CAPTURE(BM_Load, Glb, "sphere.glb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Load, BinaryStlAssimp, "sphere.stl")->Unit(benchmark::kMillisecond);

void BM_SaveGlb(benchmark::State& state) {
  const Model& model = fixture().model;
  const auto file = fixture().dir / "out.glb";
  for (auto _ : state) save_glb(model, file);
  report(state, model.triangle_count(), file);
}
BENCHMARK(BM_SaveGlb)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loupe

BENCHMARK_MAIN();
