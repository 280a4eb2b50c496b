// vote_support against the pairwise test it replaces, written out here: every vote against
// every other in index order. The sums must agree to the last bit, since the matcher's
// consensus breaks ties between supports at 1e-12 and the fits downstream follow it.

#include "inverse/vote_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace facetlab::inverse {
namespace {

std::vector<double> every_pair(const std::vector<Eigen::Vector2d>& px, const std::vector<double>& w,
                               double tolerance_px) {
  std::vector<double> support(px.size(), 0.0);
  for (std::size_t a = 0; a < px.size(); ++a)
    for (std::size_t b = 0; b < px.size(); ++b)
      if ((px[a] - px[b]).squaredNorm() <= tolerance_px * tolerance_px) support[a] += w[b];
  return support;
}

void expect_bitwise_as_every_pair(const std::vector<Eigen::Vector2d>& px,
                                  const std::vector<double>& w, double tolerance_px) {
  const std::vector<double> got = vote_support(px, w, tolerance_px);
  const std::vector<double> want = every_pair(px, w, tolerance_px);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t a = 0; a < got.size(); ++a)
    EXPECT_EQ(got[a], want[a]) << "vote " << a << " of " << px.size() << ", tolerance "
                               << tolerance_px;
}

// What a crowded neighbourhood of the matcher looks like: a few agreeing votes (the true
// displacement, spread by the centroid noise) among many scattered wrong ones, with
// weights that are not round numbers, as the matcher's normalised ones are not.
TEST(VoteSupport, ClusteredAndScatteredVotesAsEveryPair) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> window(-25.0, 25.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.4);
  for (int votes : {1, 5, 24, 25, 60, 150, 400}) {
    for (double tolerance_px : {0.3, 2.0, 2.5, 7.0}) {
      std::vector<Eigen::Vector2d> px;
      std::vector<double> w;
      const Eigen::Vector2d truth(window(rng), window(rng));
      for (int k = 0; k < votes; ++k) {
        const bool agrees = k % 5 == 0;
        px.push_back(agrees ? truth + Eigen::Vector2d(noise(rng), noise(rng))
                            : Eigen::Vector2d(window(rng), window(rng)));
        w.push_back(unit(rng) / 7.0);
      }
      expect_bitwise_as_every_pair(px, w, tolerance_px);
    }
  }
}

// Votes exactly the tolerance apart count (<=), diagonal neighbours on the lattice do not;
// votes at negative coordinates and repeated at one point.
TEST(VoteSupport, VotesExactlyTheToleranceApartAsEveryPair) {
  for (double tolerance_px : {1.0, 0.1, 2.5}) {
    std::vector<Eigen::Vector2d> px;
    std::vector<double> w;
    for (int i = -4; i <= 4; ++i)
      for (int j = -3; j <= 3; ++j) {
        px.push_back(tolerance_px * Eigen::Vector2d(i, j));
        w.push_back(0.1 + 0.01 * (i + 10 * j + 40));
      }
    px.push_back(px.front());  // a repeated vote
    w.push_back(0.3);
    expect_bitwise_as_every_pair(px, w, tolerance_px);
    // On the lattice each vote has at most its four axis neighbours and itself.
    const std::vector<double> support =
        vote_support(px, std::vector<double>(px.size(), 1.0), tolerance_px);
    EXPECT_EQ(support[4 * 7 + 3], 5.0);  // (0, 0), inside the lattice
  }
}

// Far-out and non-finite votes (the matcher makes none: its inputs are checked) are
// handled as the pairwise test handles them: a NaN vote supports nothing and has no
// support.
TEST(VoteSupport, FarAndNonFiniteVotesAsEveryPair) {
  std::vector<Eigen::Vector2d> px;
  std::vector<double> w;
  for (int k = 0; k < 40; ++k) {
    px.push_back(Eigen::Vector2d(0.5 * k, -0.25 * k));
    w.push_back(1.0 / (k + 1));
  }
  px.push_back(Eigen::Vector2d(1e300, 0.0));
  w.push_back(1.0);
  expect_bitwise_as_every_pair(px, w, 2.0);
  px.push_back(Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 0.0));
  w.push_back(1.0);
  expect_bitwise_as_every_pair(px, w, 2.0);
  EXPECT_EQ(vote_support(px, w, 2.0).back(), 0.0);
}

}  // namespace
}  // namespace facetlab::inverse
