#include "tools/manifest_csv.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "util/atomic_file.h"
#include "util/error.h"

namespace facetlab::cli {
namespace {

constexpr std::size_t kMaxIdBytes = 255;  // NAME_MAX of Linux, macOS and Windows file systems
// The one name beside the sample folders that batch writes itself.
const char* const kReservedId = "summary.csv";
const char* const kByteOrderMark = "\xEF\xBB\xBF";

std::string at_line(int line) {
  return "line " + std::to_string(line);
}

// A user's text inside a one-line message: control bytes shown as \xNN.
std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out;
}

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

std::string trimmed(const std::string& text) {
  std::size_t begin = 0, end = text.size();
  while (begin < end && is_blank(text[begin])) ++begin;
  while (end > begin && is_blank(text[end - 1])) --end;
  return text.substr(begin, end - begin);
}

std::string lower_ascii(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// Walks the text once, keeping the line count right across the three line-break styles.
class CsvReader {
 public:
  CsvReader(const std::string& text, const std::string& file) : text_(text), file_(file) {
    if (text_.compare(0, 3, kByteOrderMark) == 0) i_ = 3;
  }

  std::vector<CsvRow> rows() {
    std::vector<CsvRow> out;
    while (i_ < text_.size()) {
      if (skip_blank_line()) continue;
      CsvRow row;
      row.line = line_;
      row.fields.push_back(field());
      while (i_ < text_.size() && text_[i_] == ',') {
        ++i_;
        row.fields.push_back(field());
      }
      skip_line_break();
      out.push_back(std::move(row));
    }
    return out;
  }

 private:
  bool at_line_break() const { return text_[i_] == '\n' || text_[i_] == '\r'; }

  // Consumes CRLF, LF or CR at i_ (if any) and counts the line.
  void skip_line_break() {
    if (i_ >= text_.size()) return;
    if (text_[i_] == '\r' && i_ + 1 < text_.size() && text_[i_ + 1] == '\n') ++i_;
    ++i_;
    ++line_;
  }

  // A line of nothing but spaces and tabs is no row (editors leave them at the end).
  bool skip_blank_line() {
    std::size_t j = i_;
    while (j < text_.size() && is_blank(text_[j])) ++j;
    if (j < text_.size() && text_[j] != '\n' && text_[j] != '\r') return false;
    i_ = j;
    skip_line_break();
    return true;
  }

  [[noreturn]] void fail(int line, const std::string& problem) const {
    throw InputError(located(file_, at_line(line), problem));
  }

  void check_byte(char c) const {
    if (c == '\0') fail(line_, "NUL byte (is this a text file?)");
  }

  std::string field() {
    if (i_ < text_.size() && text_[i_] == '"') return quoted_field();
    std::string out;
    while (i_ < text_.size() && text_[i_] != ',' && !at_line_break()) {
      check_byte(text_[i_]);
      if (text_[i_] == '"')
        fail(line_, "quote inside an unquoted field (quote the whole field and double the quote)");
      out += text_[i_++];
    }
    return out;
  }

  std::string quoted_field() {
    const int opened_on = line_;
    ++i_;
    std::string out;
    for (;;) {
      if (i_ >= text_.size())
        fail(opened_on, "unterminated quote (a field opened here never closes)");
      const char c = text_[i_];
      check_byte(c);
      if (c == '"') {
        if (i_ + 1 < text_.size() && text_[i_ + 1] == '"') {
          out += '"';
          i_ += 2;
          continue;
        }
        ++i_;
        break;
      }
      // A line break inside quotes belongs to the field, but still starts a new line.
      if (c == '\n' || (c == '\r' && !(i_ + 1 < text_.size() && text_[i_ + 1] == '\n'))) ++line_;
      out += c;
      ++i_;
    }
    if (i_ < text_.size() && text_[i_] != ',' && !at_line_break())
      fail(line_, "text after a closing quote (a quote inside a quoted field is written \"\")");
    return out;
  }

  const std::string& text_;
  const std::string& file_;
  std::size_t i_ = 0;
  int line_ = 1;
};

// The sample's folder is DIR/<id>: the id must be one portable directory name.
void check_id(const std::string& id, const std::string& file, int line) {
  auto fail = [&](const std::string& problem) {
    throw InputError(located(file, at_line(line), "id '" + printable(id) + "' " + problem));
  };
  if (id.empty()) throw InputError(located(file, at_line(line), "empty id"));
  if (id.size() > kMaxIdBytes) fail("is longer than 255 bytes, too long for a directory name");
  if (id == "." || id == "..") fail("cannot be a directory name");
  if (id == kReservedId) fail("is reserved (the batch writes its summary under that name)");
  if (is_blank(id.front()) || is_blank(id.back()))
    fail("starts or ends with whitespace (not usable as a directory name)");
  for (const char c : id) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) fail("contains a control character");
    // '/' separates directories; the others are not allowed in Windows file names.
    if (std::string("/\\<>:\"|?*").find(c) != std::string::npos)
      fail(std::string("contains '") + c + "', which a directory name cannot");
  }
}

double turn_from_text(const std::string& text, const std::string& file, int line) {
  const std::string value = trimmed(text);
  if (value.empty()) return 0.0;
  errno = 0;
  char* end = nullptr;
  const double turn_deg = std::strtod(value.c_str(), &end);
  if (end != value.c_str() + value.size() || errno == ERANGE || !std::isfinite(turn_deg))
    throw InputError(located(file, at_line(line),
                             "turn_deg '" + printable(text) + "' is not a finite number (deg)"));
  return turn_deg;
}

std::string resolved(const std::string& path, const std::string& base_dir) {
  if (path.empty() || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

// Column name -> index in the row; -1 for an optional column that is absent.
struct Columns {
  int id = -1, photo = -1, rig = -1, stone = -1, turn_deg = -1;
  std::size_t count = 0;
};

Columns header_columns(const CsvRow& header, const std::string& file) {
  Columns columns;
  columns.count = header.fields.size();
  std::map<std::string, int> known = {
      {"id", -1}, {"photo", -1}, {"rig", -1}, {"stone", -1}, {"turn_deg", -1}};
  std::map<std::string, int> seen;
  for (std::size_t k = 0; k < header.fields.size(); ++k) {
    const std::string name = trimmed(header.fields[k]);
    if (!seen.emplace(name, static_cast<int>(k)).second)
      throw InputError(located(file, at_line(header.line),
                               "column '" + printable(name) + "' appears twice in the header"));
    const auto it = known.find(name);
    if (it != known.end()) it->second = static_cast<int>(k);
  }
  for (const char* required : {"id", "photo"}) {
    if (known[required] < 0)
      throw InputError(located(file, at_line(header.line),
                               std::string("the header has no '") + required +
                                   "' column (required: id,photo; optional: rig,stone,turn_deg)"));
  }
  columns.id = known["id"];
  columns.photo = known["photo"];
  columns.rig = known["rig"];
  columns.stone = known["stone"];
  columns.turn_deg = known["turn_deg"];
  return columns;
}

ManifestSample sample_from_row(const CsvRow& row, const Columns& columns, const std::string& file,
                               const std::string& base_dir) {
  if (row.fields.size() != columns.count)
    throw InputError(located(file, at_line(row.line),
                             std::to_string(row.fields.size()) + " fields, the header has " +
                                 std::to_string(columns.count)));
  auto field = [&](int column) { return column < 0 ? std::string() : row.fields[column]; };
  ManifestSample sample;
  sample.line = row.line;
  sample.id = field(columns.id);
  check_id(sample.id, file, row.line);
  if (trimmed(field(columns.photo)).empty())
    throw InputError(located(file, at_line(row.line), "empty photo"));
  sample.photo = resolved(field(columns.photo), base_dir);
  sample.rig = resolved(field(columns.rig), base_dir);
  sample.stone = resolved(field(columns.stone), base_dir);
  sample.turn_deg = turn_from_text(field(columns.turn_deg), file, row.line);
  return sample;
}

}  // namespace

std::vector<CsvRow> parse_csv(const std::string& text, const std::string& file) {
  return CsvReader(text, file).rows();
}

std::string csv_field(const std::string& value) {
  // A leading byte-order mark is quoted too: at the start of a file a reader would drop it.
  const bool plain = value.find_first_of(",\"\r\n") == std::string::npos &&
                     (value.empty() || (!is_blank(value.front()) && !is_blank(value.back()))) &&
                     value.compare(0, 3, kByteOrderMark) != 0;
  if (plain) return value;
  std::string out = "\"";
  for (const char c : value) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::vector<ManifestSample> parse_manifest(const std::string& text, const std::string& file,
                                           const std::string& base_dir) {
  const std::vector<CsvRow> rows = parse_csv(text, file);
  if (rows.empty())
    throw InputError(located(file, at_line(1), "empty manifest (expected a header id,photo,...)"));
  const Columns columns = header_columns(rows.front(), file);
  if (rows.size() == 1)
    throw InputError(located(file, at_line(rows.front().line + 1), "no samples after the header"));
  std::vector<ManifestSample> samples;
  std::map<std::string, int> line_of_id;  // lower-case id -> its line
  for (std::size_t r = 1; r < rows.size(); ++r) {
    ManifestSample sample = sample_from_row(rows[r], columns, file, base_dir);
    const auto [it, fresh] = line_of_id.emplace(lower_ascii(sample.id), sample.line);
    if (!fresh)
      throw InputError(located(file, at_line(sample.line),
                               "duplicate id '" + printable(sample.id) + "' (first on line " +
                                   std::to_string(it->second) +
                                   "; ids must differ in more than "
                                   "letter case)"));
    samples.push_back(std::move(sample));
  }
  return samples;
}

std::vector<ManifestSample> read_manifest_file(const std::string& path) {
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  return parse_manifest(read_text_file(path), path, base_dir);
}

}  // namespace facetlab::cli
