#pragma once

// `stone show`'s GemCad-style facet table: per tier, each facet's name, angle, index on the
// chosen gear and distance (forward/gear_tiers.h).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "forward/gear_tiers.h"

namespace facetlab::cli {

std::string facet_table_text(const std::vector<forward::GearTier>& tiers, int gear);
nlohmann::json facet_table_json(const std::vector<forward::GearTier>& tiers, int gear);

}  // namespace facetlab::cli
