// loupe_make_models: writes the parametric CAD models of both papers as .glb files.
#include <CLI/CLI.hpp>
#include <exception>
#include <filesystem>
#include <iostream>

#include "model_catalog.h"
#include "render/glb_writer.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Writes the parametric CAD models of loupe (component A/B, mating rod, ...) as .glb"};
  std::filesystem::path out_dir;
  app.add_option("--out", out_dir, "output folder (created if missing)")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out_dir);
    for (const auto& entry : loupe::models::model_catalog()) {
      const loupe::Model model = entry.build();
      const auto file = out_dir / (entry.name + ".glb");
      loupe::save_glb(model, file);
      std::cout << file.string() << " " << model.triangle_count() << " triangles\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "loupe_make_models: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
