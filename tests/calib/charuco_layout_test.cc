// The ChArUco layout check: a board whose markers sit in the other squares (the layout
// older OpenCV versions and other generators print for an even number of rows) is named
// as such, not just "too few corners".

#include <gtest/gtest.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/board_detection.h"

namespace facetlab::calib {
namespace {

// A flat print of a ChArUco board, `px` pixels per square and one square of white margin:
// squares of parity `black_parity` ((x + y) % 2, x along columns, y along rows from the
// top) black, the markers 0, 1, 2, ... in the white squares in row order.
cv::Mat charuco_print(int cols, int rows, int px, int black_parity, int dictionary) {
  cv::Mat image((rows + 2) * px, (cols + 2) * px, CV_8U, cv::Scalar(255));
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(dictionary);
  const int marker_px = px * 6 / 10;
  int id = 0;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const cv::Rect square((x + 1) * px, (y + 1) * px, px, px);
      if ((x + y) % 2 == black_parity) {
        image(square).setTo(0);
        continue;
      }
      cv::Mat marker;
      cv::aruco::drawMarker(dict, id++, marker_px, marker, 1);
      const int offset = (px - marker_px) / 2;
      marker.copyTo(image(cv::Rect(square.x + offset, square.y + offset, marker_px, marker_px)));
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  return image;
}

TEST(CharucoLayout, OpenCvsOwnLayoutIsFound) {
  const render::BoardSpec spec = render::parse_board_spec("charuco:7x6:20:12:DICT_5X5_100");
  // The layout OpenCV 4.6 draws.
  const cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      7, 6, 20, 12, cv::aruco::getPredefinedDictionary(spec.dictionary_id));
  cv::Mat drawn;
  board->draw(cv::Size(9 * 60, 8 * 60), drawn, 60, 1);
  const BoardDetection d = detect_board(drawn, spec, DetectionOptions{});
  EXPECT_TRUE(d.found) << d.reason;
  EXPECT_EQ(d.ids.size(), 30u);
  EXPECT_LT(charuco_layout_misfit(drawn, spec), 0.05);
}

TEST(CharucoLayout, TheOtherLayoutOfAnEvenRowBoardIsNamed) {
  const render::BoardSpec spec = render::parse_board_spec("charuco:7x6:20:12:DICT_5X5_100");
  // Find which parity OpenCV 4.6 makes black, from its own drawing's square (0, 0).
  const cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      7, 6, 20, 12, cv::aruco::getPredefinedDictionary(spec.dictionary_id));
  cv::Mat drawn;
  board->draw(cv::Size(7 * 60, 6 * 60), drawn, 0, 1);
  const int parity_of_46 = drawn.at<std::uint8_t>(30, 2) < 128 ? 0 : 1;
  const cv::Mat same = charuco_print(7, 6, 60, parity_of_46, spec.dictionary_id);
  EXPECT_TRUE(detect_board(same, spec, DetectionOptions{}).found);
  const cv::Mat other = charuco_print(7, 6, 60, 1 - parity_of_46, spec.dictionary_id);
  const BoardDetection d = detect_board(other, spec, DetectionOptions{});
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.reason.find("the markers do not fit this board's layout"), std::string::npos)
      << d.reason;
  EXPECT_GT(charuco_layout_misfit(other, spec), 1.0);
}

}  // namespace
}  // namespace facetlab::calib
