#pragma once

#include <optional>
#include <string>

#include "forward/stone.h"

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

}  // namespace facetlab::forward
