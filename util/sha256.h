#pragma once

// SHA-256 (FIPS 180-4) of a byte string, as 64 lower-case hex digits: the content hash that
// provenance records for every input file.

#include <string>

namespace facetlab {

std::string sha256_hex(const std::string& bytes);

}  // namespace facetlab
