#include "inverse/gated_assignment.h"

// dlib is used header-only. Its link-time ODR check references a symbol that only the
// compiled libdlib defines (and unoptimised builds keep the reference), so skip that
// header; the assert configuration it guards is uniform here, as nothing links libdlib.
#define DLIB_TEST_FOR_ODR_VIOLATIONS_H_
#include <dlib/assert.h>
#include <dlib/config.h>
#include <dlib/optimization/max_cost_assignment.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "util/union_find.h"

namespace facetlab::inverse {
namespace {

// Optimal partial assignment of one connected component. Rows: its predicted traces,
// then one dummy per detected trace; columns: its detected traces, then one dummy per
// predicted trace. A trace to its own dummy costs 1/2, dummy to dummy 0, anything else not
// an edge is forbidden. dlib maximises integer benefits, so benefit = ceiling - cost with
// cost in units of 1/resolution of the gate cost and forbidden = 0; ceiling exceeds the
// cost of leaving everything unmatched, so a forbidden entry is never worth it.
void assign_component(const std::vector<TraceEdge>& edges, const std::vector<int>& rows_predicted,
                      const std::vector<int>& cols_detected, std::vector<TraceMatch>* matches) {
  const long n = static_cast<long>(rows_predicted.size());
  const long m = static_cast<long>(cols_detected.size());
  const long size = n + m;
  // Entries stay <= ceiling ~ size * resolution / 2 and the total of an assignment
  // <= size * ceiling <= 1e9, far from overflow in dlib's label arithmetic.
  long resolution = std::min(1L << 20, 2000000000L / (size * (size + 2)));
  resolution = std::max(2L, resolution - resolution % 2);  // even: the dummy cost is exact
  const long ceiling = size * resolution / 2 + resolution;
  dlib::matrix<long> benefit(size, size);
  benefit = 0;
  for (long k = 0; k < n; ++k) benefit(k, m + k) = ceiling - resolution / 2;
  for (long k = 0; k < m; ++k) benefit(n + k, k) = ceiling - resolution / 2;
  for (long r = n; r < size; ++r)
    for (long c = m; c < size; ++c) benefit(r, c) = ceiling;
  for (const TraceEdge& e : edges) {
    const long cost = std::lround(e.cost * static_cast<double>(resolution));
    benefit(e.predicted, e.detected) = ceiling - cost;
  }
  const std::vector<long> column_of_row = dlib::max_cost_assignment(benefit);
  for (const TraceEdge& e : edges)
    if (column_of_row[e.predicted] == e.detected)
      matches->push_back({rows_predicted[e.predicted], cols_detected[e.detected], 0, e.cost});
}

}  // namespace

std::vector<TraceMatch> assign_gated_pairs(const std::vector<TraceEdge>& edges, int n_predicted,
                                           int n_detected) {
  // Nodes: the predicted traces, then the detected ones.
  UnionFind sets(n_predicted + n_detected);
  for (const TraceEdge& e : edges) {
    const int detected_root = sets.find(n_predicted + e.detected);
    sets.attach(sets.find(e.predicted), detected_root);
  }
  // Local indices within each component, in order of appearance.
  const std::size_t nodes = static_cast<std::size_t>(sets.size());
  std::vector<int> component_of_root(nodes, -1), local(nodes, -1);
  struct Component {
    std::vector<int> predicted, detected;
    std::vector<TraceEdge> edges;
  };
  std::vector<Component> components;
  auto local_index = [&](int node) {
    const int root = sets.find(node);
    if (component_of_root[root] < 0) {
      component_of_root[root] = static_cast<int>(components.size());
      components.emplace_back();
    }
    Component& c = components[component_of_root[root]];
    if (local[node] < 0) {
      std::vector<int>& side = node < n_predicted ? c.predicted : c.detected;
      local[node] = static_cast<int>(side.size());
      side.push_back(node < n_predicted ? node : node - n_predicted);
    }
    return std::make_pair(component_of_root[root], local[node]);
  };
  for (const TraceEdge& e : edges) {
    const auto [component, row] = local_index(e.predicted);
    const int col = local_index(n_predicted + e.detected).second;
    components[component].edges.push_back({row, col, e.cost});
  }
  std::vector<TraceMatch> matches;
  for (const Component& c : components)
    assign_component(c.edges, c.predicted, c.detected, &matches);
  return matches;
}

}  // namespace facetlab::inverse
