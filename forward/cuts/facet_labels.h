#pragma once

#include <string>
#include <vector>

#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// Name and group of one facet of a cut, listed in the same order as the cut's planes.
struct FacetLabel {
  std::string name;
  std::string group;
};

// Appends "<stem>_1" .. "<stem>_<count>" in group `group`.
void append_numbered_labels(std::vector<FacetLabel>& labels, const std::string& stem,
                            const std::string& group, int count);

// Zips planes (from a cut's templated construction with T = double) and labels into Facets;
// the numbers are copied unchanged, so Facets and planes agree bit for bit.
std::vector<Facet> labelled_facets(const std::vector<Plane<double>>& planes,
                                   const std::vector<FacetLabel>& labels);

}  // namespace facetlab::forward
