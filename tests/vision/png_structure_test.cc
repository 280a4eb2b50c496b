#include "vision/png_structure.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "util/error.h"

namespace facetlab::vision {
namespace {

std::string small_png() {
  std::vector<uchar> bytes;
  cv::imencode(".png", cv::Mat(8, 8, CV_8U, cv::Scalar(40)), bytes);
  return std::string(bytes.begin(), bytes.end());
}

// The message of the InputError `bytes` raise; empty when they pass.
std::string refusal(const std::string& bytes) {
  try {
    check_png_structure(bytes, "photo.png");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PngStructure, AWholePngPasses) {
  const std::string png = small_png();
  ASSERT_TRUE(is_png(png));
  EXPECT_EQ(refusal(png), "");
}

TEST(PngStructure, TinyAndSignatureOnlyFilesAreRefused) {
  const std::string png = small_png();
  // Shorter than the signature (is_png false), the signature alone, the signature and part
  // of the first chunk's header: each is refused by the check itself, not read past.
  for (std::size_t size : {0, 1, 4, 7, 8, 9, 19}) {
    EXPECT_NE(refusal(png.substr(0, size)), "") << size << " bytes";
  }
  EXPECT_NE(refusal("not a png"), "");
}

TEST(PngStructure, AChunkLengthPastTheEndIsRefused) {
  // The first chunk's (IHDR) length set to 2^32 - 1 and to 2^31: the length check must hold
  // without overflowing the offset arithmetic.
  for (std::uint32_t length : {0xffffffffu, 0x80000000u, 0x7ffffff0u}) {
    std::string png = small_png();
    for (int k = 0; k < 4; ++k) png[8 + k] = static_cast<char>((length >> (24 - 8 * k)) & 0xff);
    EXPECT_NE(refusal(png).find("runs past the end"), std::string::npos) << length;
  }
}

TEST(PngStructure, AChunkTypeNotOfLettersIsRefusedWithoutQuotingIt) {
  // A terminal escape where IHDR's type should be: refused, and the message carries none of
  // the file's bytes (the chunk's CRC is left as it was, so the type is what is checked).
  std::string png = small_png();
  png.replace(12, 4, "\x1b[2J");
  const std::string message = refusal(png);
  EXPECT_NE(message.find("no chunk type"), std::string::npos) << message;
  EXPECT_EQ(message.find('\x1b'), std::string::npos);
}

TEST(PngStructure, EveryTruncationAndRandomDamageIsRefusedWithoutCrashing) {
  // Every prefix of a small PNG short of the whole file ends before IEND. A changed byte in
  // a chunk's type is no letter or fails the CRC; one in its data or CRC fails the CRC (a
  // CRC-32 detects every burst of up to 32 bits, PNG spec Annex D); one in a length runs
  // past the end or moves the CRC check onto other bytes (a chance match, 2^-32 a trial,
  // does not occur for this seed).
  const std::string png = small_png();
  for (std::size_t size = 0; size < png.size(); ++size) {
    EXPECT_NE(refusal(png.substr(0, size)), "") << size << " bytes";
  }
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string damaged = png;
    const std::size_t at = 8 + rng() % (png.size() - 8);
    const char was = damaged[at];
    while (damaged[at] == was) damaged[at] = static_cast<char>(rng() & 0xff);
    EXPECT_NE(refusal(damaged), "") << "byte " << at;
  }
}

}  // namespace
}  // namespace facetlab::vision
