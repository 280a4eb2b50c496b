#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab calibrate intrinsics --images GLOB --board BOARD --out CAM.json [--model auto|5|8]
//                               [--yaml CAM.yaml] [--json]
// facetlab calibrate screen --image IMG --board BOARD --camera CAM.json|CAM.yaml
//                           --board-in-rig PLACEMENT.json --out RIG.json [--rig OLD.json]
//                           [--hole-radius-mm R] [--laser-radius-mm R] [--wavelength-nm L] ...
// facetlab calibrate check --images GLOB --board BOARD --out CHECK.json [--model auto|5|8]
void add_calibrate_command(CLI::App& app);

}  // namespace facetlab::cli
