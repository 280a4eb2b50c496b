#pragma once

// A stone's facets as a faceter reads them off a design: per facet its angle from the girdle
// plane, its index on an index gear and its distance, grouped into tiers of facets that share
// angle and distance (GemCad's `a` records, docs/formats.md).

#include <string>
#include <vector>

#include "forward/stone.h"

namespace facetlab::forward {

struct GearFacet {
  std::string name;
  // GemCad's angle: the facet's tilt from the girdle plane, + crown, - pavilion, -90 for a
  // vertical girdle facet, 0 for the table and the culet (the culet with a negative distance).
  double angle_deg = 0.0;
  // Position on the gear, in (0, gear]: azimuth = -90 deg + index * 360 deg / gear, so the
  // gear's last index points toward +y, as GemCad draws it. Fractional when off the gear.
  double index = 0.0;
  double distance_mm = 0.0;  // the facet plane's distance from the origin (positive inside)
};

struct GearTier {
  std::string group;  // table, crown, girdle, pavilion or culet, from the angle as GemCad has it
  double angle_deg = 0.0;
  double distance_mm = 0.0;
  std::vector<GearFacet> facets;  // in the stone's order
};

struct GearTierOptions {
  int gear = 96;  // teeth, 1..100000
  // Facets fall into one tier when their angle agrees to angle_resolution_deg and their
  // distance to distance_resolution_mm (both: the precision the .asc writer prints).
  double angle_resolution_deg = 1e-6;
  double distance_resolution_mm = 1e-9;
  double index_resolution = 1e-6;  // of a tooth
};

// The stone's tiers: culet, pavilion, girdle, crown, table, each group in the order its
// first facet appears in the stone. Throws InputError (naming `source`) for a gear outside
// 1..100000.
std::vector<GearTier> gear_tiers(const Stone& stone, const GearTierOptions& options,
                                 const std::string& source);

// True when the index is a whole tooth of the gear (to 1e-6 of a tooth).
bool on_gear(double index);

}  // namespace facetlab::forward
