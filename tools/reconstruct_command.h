#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab reconstruct --photo P [--photo P2 ...] --rig R [--rig R2 ...] --stone CAD
//                      --out F.json [--report F.html] [--turn-deg A ...] [fit options]
void add_reconstruct_command(CLI::App& app);

}  // namespace facetlab::cli
