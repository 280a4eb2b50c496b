#pragma once

// Parametric cuts: each cut is a function from industry parameters (angles in degrees,
// tiers in per cent of the girdle diameter, lengths in mm, counts) to facets. The conversion
// of every cut's parameters (forward/cuts/cut_values.h) and its plane construction are
// templates on the scalar type (forward/cuts/*.h), so a fit with ceres::Jet moves the very
// same parameters; the functions here are the double, validated entry points that also name
// and group the facets.
//
// Every cut is centred on the z axis with the girdle plane z = 0 and the table up (+z);
// flat plates and the prism are centred on their middle. "Girdle diameter" always means the
// corner-to-corner width of the girdle polygon (its circumscribed circle).

#include <map>
#include <string>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/cut_values.h"
#include "forward/cuts/flat.h"
#include "forward/cuts/plane.h"
#include "forward/cuts/prism.h"
#include "forward/cuts/round_brilliant.h"
#include "forward/cuts/step_cut.h"
#include "forward/material.h"
#include "forward/stone.h"

namespace facetlab::forward {

// All cuts with their parameters, defaults, units, meanings and valid ranges:
// chaton, round_brilliant, square, flat_square, flat_circle, prism.
const std::vector<CutInfo>& cut_catalogue();

// The catalogue entry of `type`, or nullptr.
const CutInfo* find_cut(const std::string& type);

// Missing parameters take their defaults. Throws InputError with one line for an unknown
// type, an unknown parameter name, a value outside its range ("cut chaton: parameter
// 'crown_angle_deg' = 95: must be in (0, 90)"), parameters that contradict each other, or a
// material that cannot be evaluated. The stone's name is the type; stone.cut holds the type
// and the complete parameter map, defaults included.
Stone make_cut(const std::string& type, const std::map<std::string, double>& parameters,
               const Material& material);

}  // namespace facetlab::forward
