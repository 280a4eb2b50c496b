#pragma once

#include <optional>
#include <string>

#include "forward/stone.h"
#include "forward/stone_geometry.h"

namespace facetlab::forward {

struct AscOptions {
  // GemCad distances are relative; the stone is scaled so that its girdle (widest extent in
  // the xy plane) has this diameter.
  double girdle_diameter_mm = 10.0;
};

// Reads a GemCad text design (.asc; its records in docs/formats.md): LF or CRLF line
// ends, Windows-1252 names (converted to UTF-8), continuation lines, fractional indices,
// negative gears. Throws InputError naming the file, the line and the problem.
Stone parse_gemcad_asc(const std::string& bytes, const std::string& file,
                       const AscOptions& options);

// The name the reader gives an index the file leaves unnamed: "<group>_a<|angle|>_i<index>",
// e.g. "crown_a29.73_i12".
std::string gemcad_default_name(const std::string& group, double angle_deg, double index);

struct AscWriteOptions {
  int gear = 96;  // index gear teeth, > 0; the gear's last index points toward +y
};

// Writes the stone as a GemCad text design (docs/formats.md, "GemCad .asc export"): one `a`
// tier per set of facets sharing angle and distance, each index named by `n <facet name>`,
// angles to 1e-6 deg, indices to 1e-6 of a tooth (fractional when a facet is off the gear),
// distances in units of the girdle radius to 1e-8, CRLF line ends. parse_gemcad_asc with
// girdle_diameter_mm = the stone's girdle diameter reads the same planes back. Throws
// InputError (naming `file`) when a table or culet plane does not lie beyond the origin,
// which GemCad cannot write.
std::string format_gemcad_asc(const Stone& stone, const StoneGeometry& geometry,
                              const std::string& file, const AscWriteOptions& options = {});

}  // namespace facetlab::forward
