// The HTML reports opened in a real browser (headless Chromium): every image loads, no panel
// renders empty, the fit status sits at the top, and the screenshot shows a drawn page. Skips,
// saying why, only when Chromium is missing.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "tests/tools/browser_check.h"
#include "tests/tools/report_fixtures.h"
#include "tests/tools/scratch_dir.h"
#include "tools/report_background.h"
#include "tools/report_html.h"
#include "util/atomic_file.h"

namespace facetlab {
namespace {

constexpr double kTopPx = 400.0;  // "at the top": within the first 400 px of a 1600 px window

class ReportInBrowser : public test::ScratchDirTest {
 protected:
  ReportInBrowser() : ScratchDirTest("facetlab_browser_") {}

  // Every check a person's first look makes; `images` the pictures the page must show.
  void expect_renders(const std::string& report, int images) {
    const test::BrowserCheck check = test::check_in_browser(report, dir_.string());
    if (!check.available) GTEST_SKIP() << check.problem;
    ASSERT_TRUE(check.problem.empty()) << check.problem;
    const nlohmann::json& page = check.page;
    EXPECT_EQ(page["images"].get<int>(), images) << page.dump();
    EXPECT_TRUE(page["broken"].empty()) << page.dump();
    EXPECT_TRUE(page["empty"].empty()) << page.dump();
    EXPECT_GE(page["panels"].get<int>(), 6) << page.dump();
    ASSERT_FALSE(page["status_top"].is_null()) << page.dump();
    EXPECT_LT(page["status_top"].get<double>(), kTopPx) << page.dump();
    EXPECT_NE(page["status_text"].get<std::string>().find("Status:"), std::string::npos);
    expect_drawn_screenshot(check.screenshot_png);
  }

  // The screenshot is the window's size and not blank: the top (title, status, summary) and
  // the page as a whole have ink on them.
  static void expect_drawn_screenshot(const std::string& path) {
    const cv::Mat shot = cv::imread(path, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(shot.empty()) << path;
    EXPECT_EQ(shot.cols, 1280);
    EXPECT_EQ(shot.rows, 1600);
    cv::Scalar mean, deviation;
    cv::meanStdDev(shot(cv::Rect(0, 0, shot.cols, static_cast<int>(kTopPx))), mean, deviation);
    EXPECT_GT(deviation[0], 10.0) << "the top of the page is blank";
    const double inked = cv::countNonZero(shot < 200) / static_cast<double>(shot.total());
    EXPECT_GT(inked, 0.01) << "almost nothing drawn";
  }
};

// A 16-bit photo of Gaussian traces at the given pixels on a noisy background.
std::string synthetic_photo_png(int width, int height, const std::vector<Eigen::Vector2d>& at) {
  cv::Mat photo(height, width, CV_32F);
  cv::randn(photo, 1000.0, 20.0);
  for (const Eigen::Vector2d& p : at) {
    for (int y = std::max(0, int(p.y()) - 12); y < std::min(height, int(p.y()) + 12); ++y) {
      for (int x = std::max(0, int(p.x()) - 12); x < std::min(width, int(p.x()) + 12); ++x) {
        const double r2 = std::pow(x - p.x(), 2) + std::pow(y - p.y(), 2);
        photo.at<float>(y, x) += static_cast<float>(30000.0 * std::exp(-r2 / (2 * 9.0)));
      }
    }
  }
  cv::Mat photo16;
  photo.convertTo(photo16, CV_16U);
  std::vector<uchar> png;
  cv::imencode(".png", photo16, png);
  return std::string(png.begin(), png.end());
}

// The report of a two-photo fit with a crowded cluster in the first photo: two overlays over
// their photos, two images (the cluster's zoomed inset reuses the first).
TEST_F(ReportInBrowser, ReconstructionReportRenders) {
  inverse::ReconstructResult result = inverse::testing::two_photo_result();
  for (int k = 0; k < 10; ++k) {
    result.photos[0].detected_px.push_back({800.0 + 15.0 * (k % 4), 600.0 + 12.0 * (k / 4)});
  }
  std::vector<std::string> backgrounds;
  for (const inverse::PhotoTraces& photo : result.photos) {
    backgrounds.push_back(cli::report_background_uri(
        synthetic_photo_png(photo.image_width_px, photo.image_height_px, photo.detected_px)));
  }
  const std::string report = path("report.html");
  write_file_atomically(report,
                        inverse::reconstruct_report_html(result, "browser check", backgrounds));
  expect_renders(report, 2);
}

// A whole fit first: Release only.
class ReportInBrowserReleaseOnly : public ReportInBrowser {};

// The report `facetlab reconstruct` writes for the demo photo: its overlay over the photo.
TEST_F(ReportInBrowserReleaseOnly, DemoReconstructReportRenders) {
  const std::string demo = std::string(FACETLAB_SOURCE_DIR) + "/testdata/demo/";
  const test::CliRun run = test::facetlab(
      "reconstruct --photo " + demo + "chaton_photo.png --rig " + FACETLAB_SOURCE_DIR +
      "/testdata/rigs/lab_plane.json --stone " + demo + "chaton_8mm_cad.json --out " +
      path("fitted.json") + " --report " + path("report.html"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  expect_renders(path("report.html"), 1);
}

}  // namespace
}  // namespace facetlab
