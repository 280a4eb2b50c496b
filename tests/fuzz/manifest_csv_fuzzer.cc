// libFuzzer target for the batch manifest reader: any input parses into samples or is
// rejected with facetlab::InputError; anything else (another exception, a crash, a sanitizer
// report) is a bug. Every row parse_csv accepts must also survive a write with csv_field and
// a second read unchanged (the summary writer relies on that).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tools/manifest_csv.h"
#include "util/error.h"

namespace {

void check_rows_round_trip(const std::vector<facetlab::cli::CsvRow>& rows) {
  std::string written;
  std::vector<facetlab::cli::CsvRow> kept;
  for (const facetlab::cli::CsvRow& row : rows) {
    // One empty or blank field alone writes as a blank line, which a reader skips.
    if (row.fields.size() == 1 && row.fields[0].find_first_not_of(" \t") == std::string::npos)
      continue;
    for (std::size_t k = 0; k < row.fields.size(); ++k)
      written += (k ? "," : "") + facetlab::cli::csv_field(row.fields[k]);
    written += "\r\n";
    kept.push_back(row);
  }
  const std::vector<facetlab::cli::CsvRow> again = facetlab::cli::parse_csv(written, "again.csv");
  if (again.size() != kept.size()) __builtin_trap();
  for (std::size_t r = 0; r < kept.size(); ++r)
    if (again[r].fields != kept[r].fields) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    check_rows_round_trip(facetlab::cli::parse_csv(text, "fuzz.csv"));
  } catch (const facetlab::InputError&) {
  }
  try {
    facetlab::cli::parse_manifest(text, "fuzz.csv", "/base");
  } catch (const facetlab::InputError&) {
  }
  return 0;
}
