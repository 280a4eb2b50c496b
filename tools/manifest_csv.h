#pragma once

// The manifest of `facetlab batch`: a CSV file (RFC 4180) with a header row naming the
// columns, one sample per row. Errors are InputError "M.csv: line N: problem" so that a
// user can go straight to the row.

#include <string>
#include <vector>

namespace facetlab::cli {

struct CsvRow {
  int line = 0;  // 1-based line on which the row starts (a quoted field may span lines)
  std::vector<std::string> fields;
};

// RFC 4180: fields separated by commas, rows by CRLF or LF (a lone CR too); a field that
// starts with a double quote runs to the matching quote and may hold commas, line breaks
// and doubled quotes (""). A UTF-8 byte-order mark is skipped; empty and whitespace-only
// lines are skipped. Throws InputError for an unterminated quote, text after a closing
// quote, a quote inside an unquoted field, or a NUL byte.
std::vector<CsvRow> parse_csv(const std::string& text, const std::string& file);

// One field as CSV: quoted (with quotes doubled) when it holds a comma, a quote or a line
// break, or starts or ends with whitespace, or starts with a byte-order mark; as-is
// otherwise. parse_csv reads it back unchanged.
std::string csv_field(const std::string& value);

struct ManifestSample {
  int line = 0;  // of the manifest, for messages
  std::string id;
  std::string photo;  // resolved against the manifest's folder
  std::string rig;    // empty: the batch's --rig
  std::string stone;  // empty: the batch's --stone
  double turn_deg = 0.0;
};

// Columns: id and photo required; rig, stone, turn_deg optional; others ignored. Relative
// paths are resolved against base_dir (empty: left as they are). Throws InputError for a
// missing or repeated column, a row whose field count differs from the header's, an id that
// cannot be a directory name or repeats another (ignoring ASCII case, since some file
// systems do), an empty photo, a turn_deg that is not a finite number, or no samples.
std::vector<ManifestSample> parse_manifest(const std::string& text, const std::string& file,
                                           const std::string& base_dir);

// Reads the file and resolves its relative paths against the file's own folder.
std::vector<ManifestSample> read_manifest_file(const std::string& path);

}  // namespace facetlab::cli
