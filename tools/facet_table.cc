#include "tools/facet_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace facetlab::cli {
namespace {

// A whole tooth without decimals, an index off the gear with two.
std::string index_text(double index) {
  char text[32];
  if (forward::on_gear(index)) {
    std::snprintf(text, sizeof text, "%.0f", std::round(index));
  } else {
    std::snprintf(text, sizeof text, "%.2f", index);
  }
  return text;
}

}  // namespace

std::string facet_table_text(const std::vector<forward::GearTier>& tiers, int gear) {
  std::ostringstream out;
  out << "facet table (gear " << gear << ", index " << gear
      << " toward +y; angle from the girdle plane, + crown, - pavilion):\n";
  int name_width = 4;  // the longest name sets the column, so the numbers line up
  for (const forward::GearTier& tier : tiers) {
    for (const forward::GearFacet& facet : tier.facets) {
      name_width = std::max(name_width, static_cast<int>(facet.name.size()));
    }
  }
  const auto padded = [&](const std::string& name) {
    return name + std::string(static_cast<size_t>(name_width) - name.size(), ' ');
  };
  char numbers[128];
  std::snprintf(numbers, sizeof numbers, " %10s %8s %12s\n", "angle_deg", "index", "distance_mm");
  out << "  tier group    " << padded("name") << numbers;
  for (size_t t = 0; t < tiers.size(); ++t) {
    for (const forward::GearFacet& facet : tiers[t].facets) {
      char lead[64];
      std::snprintf(lead, sizeof lead, "  %-4zu %-8s ", t + 1, tiers[t].group.c_str());
      std::snprintf(numbers, sizeof numbers, " %10.3f %8s %12.5f\n", facet.angle_deg,
                    index_text(facet.index).c_str(), facet.distance_mm);
      out << lead << padded(facet.name) << numbers;
    }
  }
  return out.str();
}

nlohmann::json facet_table_json(const std::vector<forward::GearTier>& tiers, int gear) {
  nlohmann::json list = nlohmann::json::array();
  for (size_t t = 0; t < tiers.size(); ++t) {
    for (const forward::GearFacet& facet : tiers[t].facets) {
      list.push_back({{"tier", t + 1},
                      {"group", tiers[t].group},
                      {"name", facet.name},
                      {"angle_deg", facet.angle_deg},
                      {"index", facet.index},
                      {"distance_mm", facet.distance_mm}});
    }
  }
  return {{"gear", gear}, {"facets", list}};
}

}  // namespace facetlab::cli
