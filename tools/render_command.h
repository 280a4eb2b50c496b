#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab render --stone S --rig R --out P.png --truth TR.json [--scene SC] [--seed N]
//                 [sensor and render options]: a forward simulation photographed by the rig's
//                 camera (docs/rendering.md), with its truth; and
// facetlab render-board --rig R --board SPEC --out P.png --truth T.json [--pose X Y Z TILT TURN]:
//                 a calibration board photographed by the rig's camera, with its true corners.
void add_render_command(CLI::App& app);

}  // namespace facetlab::cli
