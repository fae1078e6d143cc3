#include "model_catalog.h"

#include "alignment_components.h"
#include "chessboard.h"
#include "microgripper.h"
#include "peg_in_hole_parts.h"

namespace loupe::models {

const std::vector<CatalogEntry>& model_catalog() {
  static const std::vector<CatalogEntry> catalog = {
      {"component_a", [] { return make_component_a(); }},
      {"component_b", [] { return make_component_b(); }},
      {"mating_rod", [] { return make_mating_rod(); }},
      {"support_block", [] { return make_support_block(); }},
      {"micropeg", [] { return make_micropeg(); }},
      {"microgripper", [] { return make_microgripper(); }},
      {"chessboard", [] { return make_chessboard(); }},
  };
  return catalog;
}

}  // namespace loupe::models
