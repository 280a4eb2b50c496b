#pragma once

// Disjoint sets over the indices 0..size()-1 (union-find with path halving). attach() makes
// one root the child of another, so that the caller decides which root survives a merge
// (the brighter region of a flood fill, say).

#include <cstddef>
#include <numeric>
#include <vector>

namespace facetlab {

class UnionFind {
 public:
  explicit UnionFind(int count = 0) : parent_(static_cast<std::size_t>(count)) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }

  // A new singleton set; returns its index.
  int add() {
    parent_.push_back(static_cast<int>(parent_.size()));
    return parent_.back();
  }

  // The root of x's set, halving the path to it on the way.
  int find(int x) {
    while (parent(x) != x) x = parent(x) = parent(parent(x));
    return x;
  }

  // Merges the set whose root is `root` into the set whose root is `new_root`.
  void attach(int root, int new_root) { parent(root) = new_root; }

  int size() const { return static_cast<int>(parent_.size()); }

 private:
  int& parent(int x) { return parent_[static_cast<std::size_t>(x)]; }
  std::vector<int> parent_;
};

}  // namespace facetlab
