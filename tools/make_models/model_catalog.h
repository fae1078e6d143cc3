#pragma once
// Every model the generator writes, by file stem, with its default dimensions.
#include <functional>
#include <string>
#include <vector>

#include "render/model.h"

namespace loupe::models {

struct CatalogEntry {
  std::string name;  // file stem: <name>.glb
  std::function<Model()> build;
};

const std::vector<CatalogEntry>& model_catalog();

}  // namespace loupe::models
