#pragma once

#include <string>

#include "forward/stone.h"
#include "forward/stone_geometry.h"

namespace facetlab::forward {

struct SvgOptions {
  double width_px = 900;  // whole drawing; height follows from the stone's proportions
  // Facet names at the polygon centroids of top and bottom view. A name that would have to
  // shrink below 70 % of the normal size to fit its facet is replaced by a number, and a key
  // below the scale bar (<g id="label-key">) lists "N name" for every numbered facet.
  bool label_facets = true;
};

// A technical drawing of the stone as SVG 1.1, three panels side by side at one common scale:
//   top view    (<g id="top-view">)    looking down -z at the crown, up = +y, right = +x;
//   side view   (<g id="side-view">)   looking along +y, up = +z, right = +x, hidden edges dashed;
//   bottom view (<g id="bottom-view">) looking up +z at the pavilion, up = +y, right = -x.
// A view draws one <polygon> per facet facing the viewer (normal . toward-viewer > 1e-9, so
// facets seen edge-on, e.g. girdle facets with a rounding-level n_z, are not drawn) and the
// silhouette as a <path>. A scale bar (<g id="scale-bar">) and a title with the stone's name
// and facet count complete it. Names are XML-escaped; invalid UTF-8 becomes U+FFFD.
// Throws InputError when options.width_px is not a number in [100, 100000]; throws
// std::invalid_argument when `geometry` does not belong to `stone` (see mesh_export.h).
std::string format_svg_drawing(const Stone& stone, const StoneGeometry& geometry,
                               const SvgOptions& options = {});

}  // namespace facetlab::forward
