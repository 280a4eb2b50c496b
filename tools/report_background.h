#pragma once

// The photo a report's overlay draws behind the traces: a small 8-bit negative of it, so that
// the markers keep their colours on a light ground and faint traces show beside bright ones.

#include <string>

namespace facetlab::cli {

// A data URI (data:image/png;base64,...) of the photo's negative: the background (median)
// and 2 noise sigmas subtracted (noise sigma from the median absolute deviation), an asinh
// stretch with a softening of 3 noise sigmas,
// the brightest pixel black, shrunk (area average) to at most 1200 px on its larger side.
// "" when the bytes are not an image OpenCV can decode.
std::string report_background_uri(const std::string& photo_bytes);

// RFC 4648 base64 of the bytes, with padding.
std::string base64_encoded(const std::string& bytes);

}  // namespace facetlab::cli
