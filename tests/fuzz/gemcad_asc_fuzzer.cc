// libFuzzer target for the GemCad .asc reader and, on what it reads, the writer. Bad input may only
// ever end in facetlab::InputError; any other exception escapes (libFuzzer reports it) and any
// crash, sanitizer report or hang is a bug.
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
    const facetlab::forward::StoneGeometry geometry =
        facetlab::forward::compute_geometry(stone.facets, "fuzz.asc");
    // What `stone convert IN OUT.asc` does with it: write it back and read that again. A
    // design the writer refuses, or whose rounded planes no longer bound a solid, ends in
    // InputError like any bad input.
    const std::string written =
        facetlab::forward::format_gemcad_asc(stone, geometry, "fuzz_out.asc");
    facetlab::forward::parse_gemcad_asc(written, "fuzz_out.asc", facetlab::forward::AscOptions{});
  } catch (const facetlab::InputError&) {
  }
  return 0;
}
