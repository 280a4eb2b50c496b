#pragma once

// The file `facetlab reconstruct --out` writes: the fitted stone as facetlab.stone/1 plus
// a `fit` section (docs/formats.md, "Reconstruction output"). The stone reader ignores
// keys it does not know, so the fitted stone reads back as a plain stone.

#include <nlohmann/json.hpp>

#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// The fit section alone. Numbers are written as they are (nlohmann prints doubles so that
// they read back bit for bit); a number that is not finite (e.g. the sigma of a parameter
// whose covariance is singular) is written as null, since JSON has no NaN or infinity.
nlohmann::json fit_section_json(const ReconstructResult& result, const ReconstructOptions& options);

// forward::stone_to_json(result.fitted) with "fit": fit_section_json(result, options).
nlohmann::json fitted_stone_json(const ReconstructResult& result,
                                 const ReconstructOptions& options);

}  // namespace facetlab::inverse
