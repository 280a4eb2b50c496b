#pragma once

#include <chrono>

namespace facetlab::cli {

// Seconds of wall-clock time since `start`, for the progress lines and summaries.
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace facetlab::cli
