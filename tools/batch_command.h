#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab batch --manifest M.csv --rig R --stone CAD --out DIR [-j N] [fit options]
// Reconstructs every sample of the manifest (tools/manifest_csv.h) into DIR/<id>/fitted.json
// and DIR/<id>/report.html, and writes DIR/summary.csv with one row per sample in manifest
// order. A sample that fails does not stop the others; the exit code is then 1.
void add_batch_command(CLI::App& app);

}  // namespace facetlab::cli
