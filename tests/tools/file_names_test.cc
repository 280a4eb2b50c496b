#include "tools/file_names.h"

#include <gtest/gtest.h>

namespace facetlab::cli {
namespace {

TEST(FileNames, SuffixMatchesInAnyCase) {
  EXPECT_TRUE(ends_with_ignoring_case("photo.png", ".png"));
  EXPECT_TRUE(ends_with_ignoring_case("DIR/PHOTO.PNG", ".png"));
  EXPECT_TRUE(ends_with_ignoring_case("detections.Json", ".json"));
  EXPECT_TRUE(ends_with_ignoring_case(".png", ".png"));
}

TEST(FileNames, OtherOrShorterNamesDoNotMatch) {
  EXPECT_FALSE(ends_with_ignoring_case("photo.tif", ".png"));
  EXPECT_FALSE(ends_with_ignoring_case("png", ".png"));
  EXPECT_FALSE(ends_with_ignoring_case("", ".png"));
  EXPECT_FALSE(ends_with_ignoring_case("photo.png.txt", ".png"));
}

}  // namespace
}  // namespace facetlab::cli
