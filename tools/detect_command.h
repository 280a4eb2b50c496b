#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab detect --photo P --rig R --out D.json [--overlay O.png] [--mask M.png]
//                 [--gamma G] [--min-snr S] [--gain E] [--saturation-code C]
//                 [--black-level B]
void add_detect_command(CLI::App& app);

}  // namespace facetlab::cli
