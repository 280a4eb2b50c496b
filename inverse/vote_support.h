#pragma once

// The support of each displacement vote in the matcher's consensus (inverse/correspondence.h,
// step 3): the summed weight of the votes within a tolerance of it, itself included. Every
// pair of votes is tested, as before, but on contiguous coordinates and without a branch:
// the test of every vote against one vote through pointers to the matcher's candidates
// took ~20 % of a brilliant fit's samples, this ~3 %. (A grid of cells the tolerance wide,
// testing only the 3 x 3 cells around each vote, was slower: a neighbourhood holds tens of
// votes, and sorting them cost more than the pairs it saved.) Each support sums the same
// weights in the same order as the test of every pair, so the result is the same to the
// last bit.

#include <Eigen/Core>
#include <vector>

namespace facetlab::inverse {

// support[a] = sum of weight[b] over all b (in index order) with
// |displacement_px[a] - displacement_px[b]|^2 <= tolerance_px^2.
std::vector<double> vote_support(const std::vector<Eigen::Vector2d>& displacement_px,
                                 const std::vector<double>& weight, double tolerance_px);

}  // namespace facetlab::inverse
