#include "planning/internal/transition_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flatland::planning::internal {

RobotState TransitionGraph::stateAt(int node, int region, bool arriving) const {
  RobotState s = nodes_[node].state;
  if (node != kStart && node != kGoal) {
    const bool towards_b = arriving ? region == nodes_[node].a : region != nodes_[node].a;
    if (!towards_b) s.theta_rad = std::remainder(s.theta_rad + M_PI, 2 * M_PI);
  }
  return s;
}

std::vector<int> TransitionGraph::cheapestRoute() const {
  const size_t n = nodes_.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> via(n, -1);
  std::vector<bool> done(n, false);
  dist[kStart] = 0;
  for (size_t iteration = 0; iteration < n; ++iteration) {
    int u = -1;
    for (int k = 0; k < static_cast<int>(n); ++k) {
      if (!done[k] && (u < 0 || dist[k] < dist[u])) u = k;
    }
    if (u < 0 || std::isinf(dist[u])) break;
    done[u] = true;
    if (u == kGoal) break;
    for (int e : out_edges_[u]) {
      if (edges_[e].removed) continue;
      if (dist[u] + edges_[e].cost < dist[edges_[e].to]) {
        dist[edges_[e].to] = dist[u] + edges_[e].cost;
        via[edges_[e].to] = e;
      }
    }
  }
  std::vector<int> route;
  if (via[kGoal] < 0) return route;
  for (int v = kGoal; v != kStart; v = edges_[via[v]].from) route.push_back(via[v]);
  std::reverse(route.begin(), route.end());
  return route;
}

}  // namespace flatland::planning::internal
