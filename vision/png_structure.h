#pragma once

// A PNG file's chunk structure checked before it is decoded: libpng, inside OpenCV, reports
// a truncated or damaged file on stderr itself ("libpng error: ...") before OpenCV fails, so
// such a file is refused here first, with one line naming it.

#include <string>

namespace facetlab::vision {

// Whether `bytes` start with the PNG signature.
bool is_png(const std::string& bytes);

// Throws InputError naming `name` unless `bytes` start with the PNG signature, every chunk
// is whole, its CRC right, and the file ends with IEND (PNG spec, 5.3-5.6).
void check_png_structure(const std::string& bytes, const std::string& name);

}  // namespace facetlab::vision
