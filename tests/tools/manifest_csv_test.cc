// The batch manifest: RFC 4180 reading (quotes, line breaks, BOM, blank lines), the
// columns and their checks, and the line numbers the messages name.
#include "tools/manifest_csv.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "util/error.h"

namespace facetlab::cli {
namespace {

using Fields = std::vector<std::string>;

// The message of the InputError that parse_manifest throws ("" when it throws none).
std::string manifest_error(const std::string& text) {
  try {
    parse_manifest(text, "M.csv", "");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string csv_error(const std::string& text) {
  try {
    parse_csv(text, "M.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

TEST(Csv, PlainRowsWithTheirLines) {
  const std::vector<CsvRow> rows = parse_csv("a,b,c\n1,,3\n,\n", "M.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].fields, (Fields{"a", "b", "c"}));
  EXPECT_EQ(rows[1].fields, (Fields{"1", "", "3"}));
  EXPECT_EQ(rows[2].fields, (Fields{"", ""}));  // a comma alone is two empty fields
  EXPECT_EQ(rows[0].line, 1);
  EXPECT_EQ(rows[2].line, 3);
  // No final line break: the last row is still complete; a trailing comma adds a field.
  EXPECT_EQ(parse_csv("x,y", "M.csv")[0].fields, (Fields{"x", "y"}));
  EXPECT_EQ(parse_csv("x,", "M.csv")[0].fields, (Fields{"x", ""}));
  EXPECT_TRUE(parse_csv("", "M.csv").empty());
}

TEST(Csv, QuotedFieldsHoldCommasQuotesAndLineBreaks) {
  const std::vector<CsvRow> rows =
      parse_csv("\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",\"\"\nnext,row\n", "M.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].fields, (Fields{"a,b", "say \"hi\"", "two\nlines", ""}));
  // The quoted line break counts: the next row starts on line 3.
  EXPECT_EQ(rows[1].line, 3);
  EXPECT_EQ(rows[1].fields, (Fields{"next", "row"}));
  // A field that is only a doubled quote inside quotes is one quote character.
  EXPECT_EQ(parse_csv("\"\"\"\"", "M.csv")[0].fields, (Fields{"\""}));
}

TEST(Csv, LineBreakStylesBomAndBlankLines) {
  // CRLF, LF and a lone CR end rows alike; blank and whitespace-only lines are skipped but
  // still counted; the BOM is not part of the first field.
  const std::vector<CsvRow> rows =
      parse_csv("\xEF\xBB\xBFid,photo\r\n\r\n  \t\r\ns1,p1.png\rs2,p2.png\n\n", "M.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].fields, (Fields{"id", "photo"}));
  EXPECT_EQ(rows[1].line, 4);
  EXPECT_EQ(rows[1].fields, (Fields{"s1", "p1.png"}));
  EXPECT_EQ(rows[2].line, 5);
  EXPECT_EQ(rows[2].fields, (Fields{"s2", "p2.png"}));
  // CRLF inside quotes stays in the field and counts as one line.
  const std::vector<CsvRow> quoted = parse_csv("\"a\r\nb\"\r\nc\r\n", "M.csv");
  EXPECT_EQ(quoted[0].fields, (Fields{"a\r\nb"}));
  EXPECT_EQ(quoted[1].line, 3);
}

TEST(Csv, MalformedQuotingNamesTheLine) {
  // The unterminated quote opened on line 2; the message names that line, not the end.
  EXPECT_EQ(csv_error("id,photo\ns1,\"p.png\nmore\nlines\n"),
            "M.csv: line 2: unterminated quote (a field opened here never closes)");
  EXPECT_TRUE(starts_with(csv_error("a\n\"x\"y,z\n"), "M.csv: line 2: text after a closing quote"))
      << csv_error("a\n\"x\"y,z\n");
  EXPECT_TRUE(starts_with(csv_error("a\nb,c\"d\n"), "M.csv: line 2: quote inside an unquoted"));
  EXPECT_TRUE(starts_with(csv_error(std::string("a\nb\0c\n", 6)), "M.csv: line 2: NUL byte"));
  EXPECT_TRUE(starts_with(csv_error("\""), "M.csv: line 1: unterminated quote"));
}

// Brute force over every string of up to three characters from the ones CSV treats
// specially: csv_field writes each so that parse_csv reads back exactly the same fields.
TEST(Csv, FieldWriterRoundTripsEveryShortString) {
  const std::string alphabet = "a,\"\n\r ";
  std::vector<std::string> values = {""};
  for (int length = 1; length <= 3; ++length) {
    const std::size_t before = values.size();
    for (std::size_t k = 0; k < before; ++k) {
      if (values[k].size() != static_cast<std::size_t>(length - 1)) continue;
      for (const char c : alphabet) values.push_back(values[k] + c);
    }
  }
  ASSERT_EQ(values.size(), 1u + 6u + 36u + 216u);
  for (const std::string& value : values) {
    const std::string row = csv_field(value) + ",end\n" + csv_field("x") + "," + csv_field(value);
    const std::vector<CsvRow> rows = parse_csv(row, "M.csv");
    ASSERT_EQ(rows.size(), 2u) << row;
    EXPECT_EQ(rows[0].fields, (Fields{value, "end"})) << row;
    EXPECT_EQ(rows[1].fields, (Fields{"x", value})) << row;
  }
  EXPECT_EQ(csv_field("plain"), "plain");  // nothing special: written as-is
  EXPECT_EQ(csv_field("a,\"b\""), "\"a,\"\"b\"\"\"");
}

TEST(Manifest, ColumnsInAnyOrderWithOptionalOnesAndExtras) {
  const std::vector<ManifestSample> samples = parse_manifest(
      "notes,photo,turn_deg,id,rig,stone\n"
      "first,a.json,12.5,s1,r.json,\n"
      "\"with, comma\",/abs/b.png,,s2,,/abs/cad.asc\n",
      "M.csv", "/data/run");
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].id, "s1");
  EXPECT_EQ(samples[0].line, 2);
  EXPECT_EQ(samples[0].photo, "/data/run/a.json");  // relative: from the manifest's folder
  EXPECT_EQ(samples[0].rig, "/data/run/r.json");
  EXPECT_EQ(samples[0].stone, "");  // empty: the batch's --stone
  EXPECT_EQ(samples[0].turn_deg, 12.5);
  EXPECT_EQ(samples[1].photo, "/abs/b.png");  // absolute paths stay
  EXPECT_EQ(samples[1].rig, "");
  EXPECT_EQ(samples[1].stone, "/abs/cad.asc");
  EXPECT_EQ(samples[1].turn_deg, 0.0);  // empty turn: not turned
  // No base folder: paths stay as written.
  EXPECT_EQ(parse_manifest("id,photo\ns,sub/p.png\n", "M.csv", "")[0].photo, "sub/p.png");
}

TEST(Manifest, BomCrlfAndQuotedHeader) {
  const std::vector<ManifestSample> samples = parse_manifest(
      "\xEF\xBB\xBF\"id\",\"photo\"\r\ns1,\"dir with, comma/p.png\"\r\n", "M.csv", "");
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].photo, "dir with, comma/p.png");
}

TEST(Manifest, MissingRepeatedColumnsAndEmptyFiles) {
  EXPECT_TRUE(starts_with(manifest_error("id,image\ns1,p.png\n"),
                          "M.csv: line 1: the header has no 'photo' column"));
  EXPECT_TRUE(starts_with(manifest_error("photo\np.png\n"),
                          "M.csv: line 1: the header has no 'id' column"));
  EXPECT_TRUE(starts_with(manifest_error("id,photo,id\ns,p,t\n"),
                          "M.csv: line 1: column 'id' appears twice"));
  EXPECT_TRUE(starts_with(manifest_error(""), "M.csv: line 1: empty manifest"));
  EXPECT_TRUE(starts_with(manifest_error("\n\n"), "M.csv: line 1: empty manifest"));
  EXPECT_EQ(manifest_error("id,photo\n"), "M.csv: line 2: no samples after the header");
}

TEST(Manifest, FieldCountMustMatchTheHeader) {
  EXPECT_EQ(manifest_error("id,photo\ns1,p.png\ns2,p.png,extra\n"),
            "M.csv: line 3: 3 fields, the header has 2");
  EXPECT_EQ(manifest_error("id,photo\ns1\n"), "M.csv: line 2: 1 fields, the header has 2");
  // The row after a quoted two-line field is on line 4.
  EXPECT_EQ(manifest_error("id,photo\ns1,\"p\n.png\"\ns2\n"),
            "M.csv: line 4: 1 fields, the header has 2");
}

TEST(Manifest, IdsMustBeDistinctDirectoryNames) {
  EXPECT_EQ(manifest_error("id,photo\ns1,a\ns2,b\ns1,c\n"),
            "M.csv: line 4: duplicate id 's1' (first on line 2; ids must differ in more than "
            "letter case)");
  EXPECT_TRUE(starts_with(manifest_error("id,photo\nSample,a\nsample,b\n"),
                          "M.csv: line 3: duplicate id 'sample' (first on line 2"));
  for (const std::string& id :
       {std::string(""), std::string("."), std::string(".."), std::string("a/b"),
        std::string("a\\\\b"), std::string(" lead"), std::string("trail "), std::string("a:b"),
        std::string("a*b"), std::string("summary.csv"), std::string(256, 'x'),
        std::string("tab\there")}) {
    const std::string message = manifest_error("id,photo\n" + id + ",p.png\n");
    EXPECT_TRUE(starts_with(message, "M.csv: line 2: ")) << "id '" << id << "': " << message;
  }
  // A line break in a quoted id is refused, and the message stays on one line.
  const std::string message = manifest_error("id,photo\n\"two\nlines\",p.png\n");
  EXPECT_EQ(message, "M.csv: line 2: id 'two\\x0alines' contains a control character");
  // The longest name a file system takes is fine, as are spaces, commas and UTF-8 inside.
  EXPECT_EQ(manifest_error("id,photo\n" + std::string(255, 'x') + ",p.png\n"), "");
  EXPECT_EQ(manifest_error("id,photo\n\"stone 7, lot B \xC3\xA9\",p.png\n"), "");
}

TEST(Manifest, PhotoAndTurnMustBeUsable) {
  EXPECT_EQ(manifest_error("id,photo\ns1,\n"), "M.csv: line 2: empty photo");
  for (const char* turn : {"abc", "12deg", "nan", "inf", "1e999", "1,5"}) {
    const std::string text = std::string("id,photo,turn_deg\ns1,p.png,\"") + turn + "\"\n";
    EXPECT_TRUE(starts_with(manifest_error(text), "M.csv: line 2: turn_deg '"))
        << turn << ": " << manifest_error(text);
  }
  EXPECT_EQ(parse_manifest("id,photo,turn_deg\ns,p, -45 \n", "M.csv", "")[0].turn_deg, -45.0);
}

TEST(Manifest, FileIsReadWithPathsFromItsFolder) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("facetlab_manifest_csv_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "run");
  const std::string manifest = (dir / "run" / "M.csv").string();
  std::ofstream(manifest) << "id,photo,rig\ns1,photos/a.json,../rig.json\n";
  const std::vector<ManifestSample> samples = read_manifest_file(manifest);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].photo, (dir / "run" / "photos" / "a.json").string());
  EXPECT_EQ(samples[0].rig, (dir / "rig.json").string());
  // Errors name the file as given.
  std::ofstream(manifest) << "id,photo\ns1\n";
  try {
    read_manifest_file(manifest);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), manifest + ": line 2: 1 fields, the header has 2");
  }
  fs::remove_all(dir);
  EXPECT_THROW(read_manifest_file(manifest), InputError);  // no such file
}

}  // namespace
}  // namespace facetlab::cli
