#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab trace --stone STONE --scene SCENE.json --out traces.json [--tree tree.json]
//                [--plot polar.png] [--screen-plot screen.png] [--girdle-diameter-mm D]
void add_trace_command(CLI::App& app);

}  // namespace facetlab::cli
