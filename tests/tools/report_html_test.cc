#include "tools/report_html.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "tests/tools/report_fixtures.h"

namespace facetlab::inverse {
namespace {

using testing::count_of;
using testing::has_non_finite_text;
using testing::two_photo_result;

// ---------------------------------------------------------------------------------------
// A tiny well-formedness check for the HTML the report emits: every tag opened is closed in
// order (HTML void elements and self-closed SVG elements excepted), attribute quotes pair up,
// and no '>' appears in text (escaping turns it into &gt;, so a raw one means a name slipped
// through). Returns "" when the page passes, else what is wrong.
std::string tag_balance_error(const std::string& html) {
  static const std::set<std::string> void_elements = {"meta", "br", "hr", "img", "input", "link"};
  std::vector<std::string> open;
  size_t at = 0;
  while (true) {
    const size_t start = html.find('<', at);
    const std::string text =
        html.substr(at, start == std::string::npos ? std::string::npos : start - at);
    if (text.find('>') != std::string::npos) return "raw '>' in text near " + std::to_string(at);
    if (start == std::string::npos) break;
    const size_t end = html.find('>', start);
    if (end == std::string::npos) return "unterminated tag at " + std::to_string(start);
    const std::string tag = html.substr(start + 1, end - start - 1);
    at = end + 1;
    if (tag.rfind("!DOCTYPE", 0) == 0) continue;
    if (std::count(tag.begin(), tag.end(), '"') % 2 != 0) return "unpaired quote in <" + tag + ">";
    const bool closing = !tag.empty() && tag[0] == '/';
    const bool self_closed = !tag.empty() && tag.back() == '/';
    size_t name_end = closing ? 1 : 0;
    while (name_end < tag.size() && std::isalnum(static_cast<unsigned char>(tag[name_end]))) {
      ++name_end;
    }
    const std::string name = tag.substr(closing ? 1 : 0, name_end - (closing ? 1 : 0));
    if (name.empty()) return "bad tag <" + tag + ">";
    if (closing) {
      if (open.empty() || open.back() != name) {
        return "</" + name + "> closes " +
               (open.empty() ? std::string("nothing") : "<" + open.back() + ">");
      }
      open.pop_back();
    } else if (!self_closed && void_elements.count(name) == 0) {
      open.push_back(name);
    }
  }
  return open.empty() ? "" : "<" + open.back() + "> is never closed";
}

TEST(ReportHtml, NonFiniteTextCheckFindsWordsOnly) {
  EXPECT_TRUE(has_non_finite_text("rms NaN px"));
  EXPECT_TRUE(has_non_finite_text("-inf"));
  EXPECT_TRUE(has_non_finite_text(">Infinity<"));
  EXPECT_FALSE(has_non_finite_text("info nano tabular-nums"));
}

// The `name="..."` attributes of the first element that starts with `opening`, after `from`.
std::string attribute(const std::string& html, const std::string& opening, const std::string& name,
                      size_t from = 0) {
  const size_t start = html.find(opening, from);
  if (start == std::string::npos) return "";
  const size_t end = html.find('>', start);
  const std::string tag = html.substr(start, end - start);
  const size_t key = tag.find(" " + name + "=\"");
  if (key == std::string::npos) return "";
  const size_t value = key + name.size() + 3;
  return tag.substr(value, tag.find('"', value) - value);
}

std::string svg_of_class(const std::string& html, const std::string& css_class) {
  const size_t start = html.find("class=\"" + css_class + "\"");
  if (start == std::string::npos) return "";
  return html.substr(start, html.find("</svg>", start) - start);
}

TEST(ReportHtml, TagBalanceCheckerCatchesWhatItChecks) {
  EXPECT_EQ(tag_balance_error("<p><b>x</b></p>"), "");
  EXPECT_EQ(tag_balance_error("<svg><circle r=\"1\"/></svg><meta charset=\"utf-8\">"), "");
  EXPECT_NE(tag_balance_error("<p><b>x</p></b>"), "");
  EXPECT_NE(tag_balance_error("<p>x"), "");
  EXPECT_NE(tag_balance_error("<p a=\"x>y</p>"), "");
  EXPECT_NE(tag_balance_error("<p>a > b</p>"), "");
}

TEST(ReportHtml, PageIsBalancedWithOneSvgPerPhotoAndTwoPlots) {
  const std::string html = reconstruct_report_html(two_photo_result(), "chaton 5 mm");
  EXPECT_EQ(tag_balance_error(html), "");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count_of(html, "<svg"), 2u + 2u);
  EXPECT_EQ(count_of(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"overlay\""), 2u);
  EXPECT_EQ(count_of(html, "class=\"scatter\""), 1u);
  EXPECT_EQ(count_of(html, "class=\"histogram\""), 1u);
  // Self-contained: no scripts, no links, no fetched resources.
  EXPECT_EQ(count_of(html, "<script"), 0u);
  EXPECT_EQ(count_of(html, "<link"), 0u);
  EXPECT_EQ(count_of(html, "src="), 0u);
  EXPECT_EQ(count_of(html, "href="), 0u);
  EXPECT_FALSE(has_non_finite_text(html));
  EXPECT_NE(html.find("<title>chaton 5 mm</title>"), std::string::npos);
}

TEST(ReportHtml, EscapesEveryNameFromUsersFiles) {
  const std::string html = reconstruct_report_html(two_photo_result(), "<b>title</b>");
  EXPECT_EQ(count_of(html, "<script"), 0u);
  EXPECT_EQ(count_of(html, "<b>"), 0u);
  EXPECT_NE(html.find("<td>&lt;script&gt;alert(1)&lt;/script&gt;</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>a&quot;b&amp;c</td>"), std::string::npos);
  EXPECT_NE(html.find("<h1>&lt;b&gt;title&lt;/b&gt;</h1>"), std::string::npos);
  EXPECT_NE(html.find("<li>round 2: gate &lt;5 px&gt; &amp; done</li>"), std::string::npos);
  for (const char* name : {"crown_1", "table"}) {
    EXPECT_NE(html.find("<td>" + std::string(name) + "</td>"), std::string::npos) << name;
  }
}

// Bytes that are not UTF-8 and control characters cannot reach the page as they are.
TEST(ReportHtml, ReplacesInvalidUtf8AndControlCharacters) {
  ReconstructResult result;
  result.deviations = {{"bad\xff\xfe"
                        "byte\x01",
                        0.1, 0.1, 0.0, 0.1},
                       {"caf\xc3\xa9", 0, 0, 0, 0}};
  const std::string html = reconstruct_report_html(result, "t");
  EXPECT_EQ(html.find('\xff'), std::string::npos);
  EXPECT_EQ(html.find('\x01'), std::string::npos);
  EXPECT_NE(html.find("<td>bad\xef\xbf\xbd\xef\xbf\xbd"
                      "byte\xef\xbf\xbd</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td>caf\xc3\xa9</td>"), std::string::npos);  // valid UTF-8 stays
}

TEST(ReportHtml, OverlayIsTheImageInPixelsWithMagnifiedResidualLines) {
  const std::string html = reconstruct_report_html(two_photo_result(), "t");
  // OpenCV pixels: the image spans [-0.5, w - 0.5) x [-0.5, h - 0.5), v down.
  EXPECT_EQ(
      attribute(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"overlay\"", "viewBox"),
      "-0.50 -0.50 2000.00 1500.00");
  const std::string overlay = svg_of_class(html, "overlay");
  EXPECT_EQ(count_of(overlay, "<circle"), 3u + 2u);  // 3 detected dots, 2 CAD circles
  // The three residuals have squared lengths 0.3125, 0.0625, 0.015625 px^2: RMS 0.3608 px.
  // 3 % of 2000 px is 60 px = 166 x the RMS, rounded down to the 1-2-5 series: x100.
  // Detection (100, 200), fitted prediction (100.5, 199.75): the line ends at detection +
  // 100 x (prediction - detection) = (150, 175).
  EXPECT_NE(html.find("magnified \u00d7100."), std::string::npos);
  const std::string lines = attribute(overlay, "<path class=\"residual\"", "d");
  EXPECT_NE(lines.find("M100.00 200.00L150.00 175.00"), std::string::npos) << lines;
  // (1500, 700) -> (1500.25, 700): ends at (1525, 700). Photo 2's residual is not drawn here.
  EXPECT_NE(lines.find("M1500.00 700.00L1525.00 700.00"), std::string::npos) << lines;
  EXPECT_EQ(count_of(lines, "M"), 2u);
  // Two fitted crosses of two strokes each.
  EXPECT_EQ(count_of(attribute(overlay, "<path class=\"fitted\"", "d"), "M"), 4u);
}

TEST(ReportHtml, MagnificationDrawsTheRmsAsAboutThreePerCentOfTheImage) {
  // 0.03 x 2000 px / RMS, rounded down to 1, 2 or 5 x 10^k, within [20, 10000].
  EXPECT_EQ(overlay_residual_magnification(0.2, 2000), 200.0);     // 300 -> 200
  EXPECT_EQ(overlay_residual_magnification(0.3, 2000), 200.0);     // exactly 200 stays
  EXPECT_EQ(overlay_residual_magnification(0.06, 2000), 1000.0);   // exactly 1000 stays
  EXPECT_EQ(overlay_residual_magnification(0.1, 2000), 500.0);     // 600 -> 500
  EXPECT_EQ(overlay_residual_magnification(5.0, 2000), 20.0);      // 12: the floor
  EXPECT_EQ(overlay_residual_magnification(1e-6, 2000), 10000.0);  // the ceiling
  EXPECT_EQ(overlay_residual_magnification(1e-320, 2000), 10000.0);
  EXPECT_EQ(overlay_residual_magnification(0.0, 2000), 20.0);
  EXPECT_EQ(overlay_residual_magnification(std::nan(""), 2000), 20.0);
  EXPECT_EQ(overlay_residual_magnification(0.2, 0.0), 20.0);
}

TEST(ReportHtml, ScatterPutsATraceOfResidualRmsOnTheRmsCircle) {
  ReconstructResult result;
  result.rms_px = 0.5;
  // Residual detected - predicted = (0.5, 0): exactly at the RMS distance from the origin.
  result.residuals = {{0, {10.5, 20.0}, {10.0, 20.0}, "", "", {}, {}},
                      {0, {10.0, 20.25}, {10.0, 20.0}, "", "", {}, {}}};  // dv = +0.25: below
  const std::string scatter = svg_of_class(reconstruct_report_html(result, "t"), "scatter");
  const double centre_x = std::stod(attribute(scatter, "<circle class=\"rms\"", "cx"));
  const double centre_y = std::stod(attribute(scatter, "<circle class=\"rms\"", "cy"));
  const double radius = std::stod(attribute(scatter, "<circle class=\"rms\"", "r"));
  const size_t first = scatter.find("<circle cx", scatter.find("<g class=\"points\""));
  const size_t second = scatter.find("<circle cx", first + 1);
  ASSERT_NE(second, std::string::npos);
  const double first_x = std::stod(attribute(scatter, "<circle cx", "cx", first));
  const double first_y = std::stod(attribute(scatter, "<circle cx", "cy", first));
  EXPECT_NEAR(first_x - centre_x, radius, 0.02);  // three numbers rounded to 0.01
  EXPECT_NEAR(first_y, centre_y, 0.011);
  const double second_x = std::stod(attribute(scatter, "<circle cx", "cx", second));
  const double second_y = std::stod(attribute(scatter, "<circle cx", "cy", second));
  EXPECT_NEAR(second_x, centre_x, 0.011);
  EXPECT_NEAR(second_y - centre_y, radius / 2, 0.02);  // dv grows downward, as in the image
}

TEST(ReportHtml, HistogramCountsResidualMagnitudes) {
  ReconstructResult result;
  result.rms_px = 1.0;
  // Magnitudes 1, 1, 1 (3-4-5 scaled: (0.6, 0.8)) and 2: at least five bins over [0, 2], so
  // the ones and the two fall in different bins, three to one.
  result.residuals = {{0, {1.0, 0.0}, {0.0, 0.0}, "", "", {}, {}},
                      {0, {0.0, 1.0}, {0.0, 0.0}, "", "", {}, {}},
                      {0, {0.6, 0.8}, {0.0, 0.0}, "", "", {}, {}},
                      {0, {2.0, 0.0}, {0.0, 0.0}, "", "", {}, {}}};
  const std::string histogram = svg_of_class(reconstruct_report_html(result, "t"), "histogram");
  const size_t bars = histogram.find("<g class=\"bars\"");
  const std::string group = histogram.substr(bars, histogram.find("</g>", bars) - bars);
  ASSERT_EQ(count_of(group, "<rect"), 2u) << group;
  const double first = std::stod(attribute(group, "<rect", "height"));
  const double second = std::stod(attribute(group, "<rect", "height", group.find("<rect") + 1));
  EXPECT_NEAR(first / second, 3.0, 0.01);
}

TEST(ReportHtml, NumbersCarrySensiblePrecision) {
  const std::string html = reconstruct_report_html(two_photo_result(), "t");
  EXPECT_NE(html.find("2.500 px (CAD) \u2192 0.123 px (fitted)"), std::string::npos);
  EXPECT_NE(html.find("1.23 s"), std::string::npos);
  // A deviation shows its sigma to two significant digits and itself to the same place, at
  // least 4 decimals (0.1 um, 0.0001 deg).
  EXPECT_NE(html.find("0.01235 \u00b1 0.00021"), std::string::npos);
  EXPECT_NE(html.find("0.1000 \u00b1 0.0100"), std::string::npos);
  EXPECT_NE(html.find("-0.0020 \u00b1 0.0010"), std::string::npos);
  // A parameter: sigma 0.0123 -> 0.012, at least as many decimals as its prior sigma needs.
  EXPECT_NE(html.find("0.100 \u00b1 0.012"), std::string::npos);
  EXPECT_NE(html.find("2.100 \u00b1 0.049"), std::string::npos);
}

TEST(ReportHtml, FlagsDeviationsBeyondThreeSigmaAndHeldParameters) {
  const std::string html = reconstruct_report_html(two_photo_result(), "t");
  // crown_1's normal (0.1 vs 0.01), <script>'s normal (0.0123 vs 0.00021) and table's
  // distance (0.05 vs 0.01); crown_1's distance is 1 sigma, table's normal 0.5 sigma.
  EXPECT_EQ(count_of(html, "<td class=\"beyond-3-sigma\">"), 3u);
  EXPECT_NE(html.find("<td class=\"beyond-3-sigma\">0.1000 \u00b1 0.0100</td>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"beyond-3-sigma\">0.0500 \u00b1 0.0100</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>0.0020 \u00b1 0.0040</td>"), std::string::npos);  // table normal
  EXPECT_EQ(count_of(html, "<tr class=\"held\">"), 1u);
  EXPECT_EQ(count_of(html, "held at prior</td>"), 1u);
  EXPECT_EQ(count_of(html, "<td class=\"few-traces\">"), 0u);
  EXPECT_NE(html.find("<td>12</td></tr>"), std::string::npos);
  // One trace fewer and the table rests on too few to show a wrong match.
  ReconstructResult few = two_photo_result();
  few.deviations[2].matched_traces = kFewTraces - 1;
  const std::string flagged = reconstruct_report_html(few, "t");
  EXPECT_EQ(count_of(flagged, "<td class=\"few-traces\">"), 1u);
  EXPECT_NE(flagged.find("<td class=\"few-traces\">2</td></tr>"), std::string::npos);
  EXPECT_EQ(count_of(html, ">determined</td>"), 2u);
}

// Extremes: nothing at all, and nothing finite.
TEST(ReportHtml, EmptyResultGivesAValidPage) {
  const std::string html = reconstruct_report_html(ReconstructResult{}, "");
  EXPECT_EQ(tag_balance_error(html), "");
  EXPECT_FALSE(has_non_finite_text(html));
  EXPECT_EQ(count_of(html, "<svg"), 2u);  // the two plots, empty
  EXPECT_NE(html.find("No photos."), std::string::npos);
  EXPECT_EQ(count_of(html, "no matched traces"), 2u);
  EXPECT_NE(html.find("<title>facetlab reconstruction</title>"), std::string::npos);
}

TEST(ReportHtml, NonFiniteValuesAreNeitherPrintedNorDrawn) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ReconstructResult result;
  result.rms_px = nan;
  result.rms_cad_px = inf;
  result.time_s = -inf;
  PhotoTraces photo;  // no image size: the overlay shows the traces' extent
  photo.detected_px = {{nan, 1.0}, {10.0, 20.0}};
  photo.predicted_cad_px = {{inf, inf}};
  photo.predicted_fitted_px = {{nan, nan}};
  result.photos = {photo};
  result.residuals = {{0, {nan, 0.0}, {0.0, 0.0}, "", "", {}, {}},
                      {0, {10.0, 20.0}, {10.5, 20.0}, "", "", {}, {}}};
  result.deviations = {{"crown_1", nan, inf, -inf, nan}};
  result.parameters = {{"p", nan, inf, 0.0, false}};
  const std::string html = reconstruct_report_html(result, "t");
  EXPECT_EQ(tag_balance_error(html), "");
  EXPECT_FALSE(has_non_finite_text(html));
  EXPECT_EQ(count_of(html, "<td class=\"beyond-3-sigma\">"), 0u);
  const std::string overlay = svg_of_class(html, "overlay");
  EXPECT_EQ(count_of(overlay, "<circle"), 1u);  // only the finite detection
  // Extent of the one finite point (10, 20) with a 10 px margin.
  EXPECT_EQ(
      attribute(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"overlay\"", "viewBox"),
      "0.00 10.00 20.00 20.00");
}

TEST(ReportHtml, PhotoWithoutTracesOrSizeStillGetsItsFrame) {
  ReconstructResult result;
  result.photos = {PhotoTraces{}};
  const std::string html = reconstruct_report_html(result, "t");
  EXPECT_EQ(tag_balance_error(html), "");
  EXPECT_EQ(count_of(html, "<svg"), 3u);
  EXPECT_FALSE(has_non_finite_text(html));
}

// The status is the first section: an ok fit says so; an unreliable one is drawn in red
// (its own class) with every reason, escaped, before the summary.
TEST(ReportHtml, StatusComesFirstAndAnUnreliableOneGivesItsReasons) {
  ReconstructResult result = two_photo_result();
  const std::string ok = reconstruct_report_html(result, "t");
  EXPECT_NE(ok.find("<section id=\"status\" class=\"status-ok\">"), std::string::npos);
  EXPECT_EQ(ok.find("status-reasons"), std::string::npos);
  result.status = "unreliable";
  result.status_reasons = {"Only 3 traces matched.", "Facet <x> moved 3 deg."};
  const std::string html = reconstruct_report_html(result, "t");
  EXPECT_EQ(tag_balance_error(html), "");
  const std::size_t status = html.find("<section id=\"status\" class=\"status-unreliable\">");
  ASSERT_NE(status, std::string::npos);
  EXPECT_LT(status, html.find("<section id=\"summary\""));
  EXPECT_NE(html.find("<li>Only 3 traces matched.</li>"), std::string::npos);
  EXPECT_NE(html.find("<li>Facet &lt;x&gt; moved 3 deg.</li>"), std::string::npos);
  // The red comes from the stylesheet's rule for that class.
  EXPECT_NE(html.find("#status.status-unreliable { border: 2px solid #c00;"), std::string::npos);
}

}  // namespace
}  // namespace facetlab::inverse
