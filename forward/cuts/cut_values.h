#pragma once

#include <map>
#include <string>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "util/math.h"

namespace facetlab::forward {

// A cut's parameter values in the order of its catalogue entry (CutInfo::parameters) and in
// the catalogue's units (deg, %, mm, counts): what each cut's templated parameter formulas
// read, so that make_cut (T = double) and a fit (T = ceres::Jet) convert them alike.
// values[i] moves the planes; layout[i], always double, decides which facets exist (girdle
// and culet switches, counts): make_cut passes the same numbers twice, a fit the CAD's, so
// the facet set stays the CAD's while the values move.
template <typename T>
struct CutValues {
  const T* values;
  const double* layout;
};

// The value of `name` in a parameter map that make_cut has completed with defaults.
double parameter_value(const std::map<std::string, double>& parameters, const std::string& name);

// The values of a complete parameter map (defaults filled in) in the order of `info`.
std::vector<double> catalogue_order_values(const CutInfo& info,
                                           const std::map<std::string, double>& parameters);

// The catalogue's units to the planes': degrees to radians, per cent to a fraction.
template <typename T>
T radians_from_degrees(const T& degrees) {
  return degrees * kRadPerDeg;
}
template <typename T>
T fraction_from_percent(const T& percent) {
  return percent / 100.0;
}

}  // namespace facetlab::forward
