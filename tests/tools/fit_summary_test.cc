#include "tools/fit_summary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "tests/tools/report_fixtures.h"

namespace facetlab::inverse {
namespace {

using testing::count_of;
using testing::has_non_finite_text;
using testing::two_photo_result;

TEST(FitSummary, SaysRmsMatchedAndTheLargestDeviations) {
  const std::string summary = format_fit_summary(two_photo_result());
  EXPECT_EQ(count_of(summary, "\n"), 5u);
  EXPECT_EQ(summary.rfind("status: ok\nrms ", 0), 0u) << summary;
  EXPECT_EQ(summary.back(), '\n');
  EXPECT_NE(summary.find("rms 2.500 px (CAD) -> 0.123 px (fitted), 3 traces matched, unmatched 2 "
                         "predicted and 1 detected\n"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("4 rounds, 37 solver iterations, 1.23 s; 2 of 3 parameters determined\n"),
            std::string::npos)
      << summary;
  // Largest normal: crown_1 (0.1 deg); largest |distance|: table (0.05 mm).
  EXPECT_NE(summary.find("largest normal deviation: crown_1 0.1000 +- 0.0100 deg\n"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("largest distance deviation: table 0.0500 +- 0.0100 mm\n"),
            std::string::npos)
      << summary;
  for (char c : summary) {
    EXPECT_TRUE(c == '\n' || (c >= 0x20 && c <= 0x7E)) << "non-ASCII in " << summary;
  }
}

// With the cut model the summary's third line gives the cut's values, held ones marked.
TEST(FitSummary, ListsTheCutValuesOfTheCutModel) {
  ReconstructResult result = two_photo_result();
  FittedParameter crown{"cut.crown_angle_deg", 40.30031, 0.00091, 1.0, true};
  FittedParameter table{"cut.table_pct", 50.0, 0.625, 0.625, false};
  result.parameters.insert(result.parameters.begin(), {crown, table});
  const std::string summary = format_fit_summary(result);
  EXPECT_EQ(count_of(summary, "\n"), 6u);
  EXPECT_NE(summary.find("\ncut: crown_angle_deg 40.30031 +- 0.00091, table_pct 50.0000 +- 0.6250 "
                         "(held)\nlargest normal"),
            std::string::npos)
      << summary;
}

TEST(FitSummary, ListsTheFittedLaserTiltsOfEveryPhoto) {
  ReconstructResult result = two_photo_result();
  result.parameters.push_back({"photo_1.laser_tilt_x_deg", 0.25581, 0.01432, 1.0, true});
  result.parameters.push_back({"photo_1.laser_tilt_y_deg", -0.17558, 0.01311, 1.0, true});
  result.parameters.push_back({"photo_2.laser_tilt_x_deg", 0.0, 0.9, 1.0, false});
  result.parameters.push_back({"photo_2.laser_tilt_y_deg", 0.0, 0.9, 1.0, false});
  const std::string summary = format_fit_summary(result);
  EXPECT_EQ(count_of(summary, "\n"), 6u);
  EXPECT_NE(summary.find("\nlaser tilt (deg): photo_1 x 0.2558 +- 0.0143, y -0.1756 +- 0.0131, "
                         "photo_2 x 0.0000 +- 0.9000 (held), y 0.0000 +- 0.9000 (held)\n"),
            std::string::npos)
      << summary;
}

// Normals held at the CAD are listed by facet, the first eight in the stone's order; held
// distances and other held parameters are not normals.
TEST(FitSummary, ListsTheNormalsHeldAtTheCad) {
  ReconstructResult result = two_photo_result();
  for (int i = 0; i < 10; ++i) {
    const std::string facet = "upper_girdle_" + std::to_string(i + 1);
    const bool held = i != 2;  // nine held, upper_girdle_3 determined
    result.parameters.push_back({facet + ".slope_dev_deg", 0.0, 1.0, 1.0, !held});
    result.parameters.push_back({facet + ".azimuth_dev_deg", 0.0, 1.0, 1.0, !held});
    result.parameters.push_back({facet + ".distance_mm", 3.0, 0.05, 0.05, false});
  }
  result.parameters.push_back({"slope_dev_deg", 0.0, 1.0, 1.0, false});  // no facet name
  const std::string summary = format_fit_summary(result);
  EXPECT_NE(summary.find("\nnormals held at the CAD (not determined by the photos; photos of "
                         "the stone turned on its seat may determine them): upper_girdle_1, "
                         "upper_girdle_2, upper_girdle_4, upper_girdle_5, upper_girdle_6, "
                         "upper_girdle_7, upper_girdle_8, upper_girdle_9 and 1 more\n"),
            std::string::npos)
      << summary;
  EXPECT_EQ(format_fit_summary(two_photo_result()).find("normals held"), std::string::npos);
}

// Facets on fewer than kFewTraces traces are listed, the first eight in the stone's order.
TEST(FitSummary, ListsTheFacetsOnTooFewTracesToShowAWrongMatch) {
  ReconstructResult result = two_photo_result();
  result.deviations.clear();
  for (int i = 0; i < 11; ++i)  // traces 0 1 2 3 0 1 2 3 0 1 2: nine facets on fewer than 3
    result.deviations.push_back({"f" + std::to_string(i), 0.01, 0.01, 0.0, 0.01, i % 4});
  const std::string summary = format_fit_summary(result);
  EXPECT_NE(summary.find("\nfew traces (< 3, a wrong match would go unseen): f0 0, f1 1, f2 2, "
                         "f4 0, f5 1, f6 2, f8 0, f9 1 and 1 more\n"),
            std::string::npos)
      << summary;
}

TEST(FitSummary, EmptyAndNonFiniteResultsStayReadable) {
  EXPECT_NE(format_fit_summary(ReconstructResult{}).find("no facet deviations\n"),
            std::string::npos);
  ReconstructResult result;
  result.matched = 3;
  result.rms_px = std::numeric_limits<double>::quiet_NaN();
  result.deviations = {{"bad\nname", std::nan(""), 0.1, 0.2, 0.1, 4}};
  const std::string summary = format_fit_summary(result);
  EXPECT_FALSE(has_non_finite_text(summary)) << summary;
  EXPECT_NE(summary.find("-> n/a px (fitted)"), std::string::npos) << summary;
  // The NaN normal is skipped; the distance line names the facet with its newline replaced.
  EXPECT_EQ(summary.find("largest normal deviation"), std::string::npos) << summary;
  EXPECT_NE(summary.find("largest distance deviation: bad?name 0.2000 +- 0.1000 mm\n"),
            std::string::npos)
      << summary;
  EXPECT_EQ(count_of(summary, "\n"), 4u);
}

// An unreliable fit says so first, one indented line per reason; with nothing matched there
// is no rms to print, not a zero one that reads as a perfect fit.
TEST(FitSummary, UnreliableFitGivesItsReasonsAndNoRmsWhenNothingMatched) {
  ReconstructResult result = two_photo_result();
  result.matched = 0;
  result.rms_px = result.rms_cad_px = 0.0;
  result.status = "unreliable";
  result.status_reasons = {"No predicted trace matched.", "Second reason."};
  const std::string summary = format_fit_summary(result);
  EXPECT_EQ(summary.rfind("status: unreliable\n  No predicted trace matched.\n  Second reason.\n"
                          "no rms (nothing matched), 0 traces matched",
                          0),
            0u)
      << summary;
  EXPECT_EQ(summary.find("0.000 px"), std::string::npos) << summary;
}

}  // namespace
}  // namespace facetlab::inverse
