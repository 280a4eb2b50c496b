// libFuzzer target for the GemCad .asc reader. Bad input may only ever end in
// facetlab::InputError; any other exception escapes (libFuzzer reports it) and any crash,
// sanitizer report or hang is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "forward/gemcad_asc.h"
#include "forward/stone_geometry.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const facetlab::forward::Stone stone =
        facetlab::forward::parse_gemcad_asc(bytes, "fuzz.asc", facetlab::forward::AscOptions{});
    // What read_stone_file does next with an imported design.
    facetlab::forward::compute_geometry(stone.facets, "fuzz.asc");
  } catch (const facetlab::InputError&) {
  }
  return 0;
}
