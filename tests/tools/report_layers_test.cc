// The reconstruction report's photo, axes and zoomed inset, and the wording of its summary.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "tests/tools/report_fixtures.h"
#include "tools/report_background.h"
#include "tools/report_format.h"
#include "tools/report_html.h"
#include "tools/report_plots.h"

namespace facetlab {
namespace {

using inverse::testing::count_of;

// RFC 4648 section 10's test vectors.
TEST(ReportBackground, Base64MatchesTheRfcVectors) {
  EXPECT_EQ(cli::base64_encoded(""), "");
  EXPECT_EQ(cli::base64_encoded("f"), "Zg==");
  EXPECT_EQ(cli::base64_encoded("fo"), "Zm8=");
  EXPECT_EQ(cli::base64_encoded("foo"), "Zm9v");
  EXPECT_EQ(cli::base64_encoded("foob"), "Zm9vYg==");
  EXPECT_EQ(cli::base64_encoded("fooba"), "Zm9vYmE=");
  EXPECT_EQ(cli::base64_encoded("foobar"), "Zm9vYmFy");
}

std::string base64_decoded(const std::string& text) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned value = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    value = (value << 6) | static_cast<unsigned>(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((value >> bits) & 0xFF);
    }
  }
  return out;
}

// A 16-bit photo, flat at 1000 with one bright square: the negative is white where the photo
// is background and black at its brightest pixel, shrunk to 1200 px on its larger side.
TEST(ReportBackground, NegativeOfThePhotoShrunk) {
  cv::Mat photo(1500, 2400, CV_16U, cv::Scalar(1000));
  cv::randn(photo, 1000, 10);
  photo(cv::Rect(1200, 700, 40, 40)).setTo(cv::Scalar(60000));
  std::vector<uchar> png;
  cv::imencode(".png", photo, png);
  const std::string uri = cli::report_background_uri(std::string(png.begin(), png.end()));
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  const std::string bytes = base64_decoded(uri.substr(prefix.size()));
  const cv::Mat negative =
      cv::imdecode(std::vector<uchar>(bytes.begin(), bytes.end()), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(negative.cols, 1200);
  ASSERT_EQ(negative.rows, 750);
  EXPECT_EQ(negative.type(), CV_8U);
  EXPECT_EQ(negative.at<uchar>(360, 610), 0);    // inside the square (halved coordinates)
  EXPECT_GT(negative.at<uchar>(100, 100), 200);  // background
  EXPECT_EQ(cli::report_background_uri("not an image"), "");
}

inverse::ReconstructResult crowded_result() {
  inverse::ReconstructResult result = inverse::testing::two_photo_result();
  for (int k = 0; k < 10; ++k) {
    result.photos[0].detected_px.push_back({800.0 + 15.0 * (k % 4), 600.0 + 12.0 * (k / 4)});
  }
  return result;
}

// The fixture's 3 traces spread over a 2000 x 1500 image are not crowded; 10 more within
// 45 x 24 px are, and the window (a fifth of 2000 px) holds them all, inside the image.
TEST(ReportLayers, CrowdedWindowFindsTheCluster) {
  const inverse::ReconstructResult spread = inverse::testing::two_photo_result();
  const auto extent = inverse::report::overlay_extent(spread, 0);
  EXPECT_FALSE(inverse::report::crowded_window(spread, 0, extent).has_value());
  const inverse::ReconstructResult crowded = crowded_result();
  const auto window = inverse::report::crowded_window(crowded, 0, extent);
  ASSERT_TRUE(window.has_value());
  EXPECT_DOUBLE_EQ(window->width, 400.0);
  EXPECT_DOUBLE_EQ(window->height, 400.0);
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector2d p = crowded.photos[0].detected_px[3 + k];
    EXPECT_GE(p.x(), window->left);
    EXPECT_LE(p.x(), window->left + window->width);
    EXPECT_GE(p.y(), window->top);
    EXPECT_LE(p.y(), window->top + window->height);
  }
  EXPECT_GE(window->left, extent.left);
  EXPECT_LE(window->top + window->height, extent.top + extent.height);
}

TEST(ReportLayers, PhotoAxesAndInsetInTheReport) {
  const std::string html =
      inverse::reconstruct_report_html(crowded_result(), "t", {"data:image/png;base64,AAAA"});
  // The first photo's overlay carries the photo, its inset refers to it; the second photo
  // has none.
  EXPECT_EQ(count_of(html,
                     "<image class=\"photo\" id=\"photo-1\" x=\"-0.5\" y=\"-0.5\" "
                     "width=\"2000.00\" height=\"1500.00\" preserveAspectRatio=\"none\" "
                     "opacity=\"0.5\" href=\"data:image/png;base64,AAAA\"/>"),
            1u);
  EXPECT_EQ(count_of(html, "<image"), 1u);
  EXPECT_EQ(count_of(html, "<use class=\"photo\" href=\"#photo-1\"/>"), 1u);
  EXPECT_EQ(count_of(html, "class=\"overlay-zoom\""), 1u);
  EXPECT_EQ(count_of(html, "<rect class=\"zoom-marker\""), 1u);
  EXPECT_NE(html.find("The most crowded part, zoomed \u00d75"), std::string::npos);
  // Axes on both overlays and the inset, besides the scatter's and the histogram's own; u ticks
  // every 500 px on a 2000 px image.
  EXPECT_EQ(count_of(html, "<g class=\"axes\">"), 3u + 2u);
  EXPECT_NE(html.find(">1000</text>"), std::string::npos);
  EXPECT_NE(html.find("Behind them the photo, as a negative."), std::string::npos);
}

// Facets beyond 3 sigma say the stone differs from its CAD, not that the fit failed.
TEST(ReportLayers, SummarySaysTheStoneDiffersFromItsCad) {
  const std::string html = inverse::reconstruct_report_html(crowded_result(), "t");
  EXPECT_EQ(html.find("facets beyond 3"), std::string::npos);
  EXPECT_NE(html.find("<th>differences from the CAD</th><td>3 of 3 facets differ from the CAD "
                      "beyond 3\u03c3: the stone as cut differs measurably from its design"),
            std::string::npos)
      << html;
  EXPECT_NE(inverse::report::cad_difference_html(0, 17).find("0 of 17 facets differ"),
            std::string::npos);
}

}  // namespace
}  // namespace facetlab
