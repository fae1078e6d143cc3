// `loupe model-info`: what a model file holds (parts, size, datums), as loupe reads it.
#include <iomanip>
#include <iostream>

#include "app/commands.h"
#include "render/model_io.h"

namespace loupe::app {

void add_model_info_command(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto units = std::make_shared<std::string>("mm");
  CLI::App* cmd = app.add_subcommand("model-info", "Print the parts, bounds and datums of a model file");
  cmd->add_option("file", *file, "Model file (.glb, .gltf, .stl, .obj, .ply, .3mf, ...)")->required();
  cmd->add_option("--units", *units, "Length unit of the file: mm, um, cm, m, in");
  cmd->callback([file, units] {
    ModelLoadOptions options;
    options.units = *units;
    const Model m = load_model(*file, options);
    const AlignedBox box = m.bounds();
    std::cout << std::fixed << std::setprecision(4);
    std::cout << "model " << m.name << ": " << m.parts.size() << " parts, " << m.triangle_count()
              << " triangles\n";
    std::cout << "bounds (mm): [" << box.min.transpose() << "] .. [" << box.max.transpose() << "]\n";
    for (const auto& p : m.parts) {
      std::cout << "  part " << p.name << ": " << p.triangle_count() << " triangles\n";
    }
    for (const auto& d : m.datums) {
      std::cout << "  datum " << d.name << " (" << to_string(d.kind) << "): [" << d.point.transpose() << "]";
      if (d.kind != Datum::Kind::kPoint) std::cout << " [" << d.other.transpose() << "]";
      std::cout << '\n';
    }
  });
}

}  // namespace loupe::app
