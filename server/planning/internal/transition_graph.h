// The transition graph of the multi-region planner (JFR 2009 section 6.4): node 0 is the
// start, node 1 the goal, the others transitions between two regions; directed edges join
// nodes that share a region (a mode), priced by the cost models until a primitive planner
// solves them (their true cost) or fails (removed).
#pragma once

#include <vector>

#include "planning/plan.h"

namespace flatland::planning::internal {

struct GraphNode {
  std::vector<int> regions;  // one for the start and goal, two for a transition
  RobotState state;
  int a = -1;  // a transition's heading points away from region `a`
};

struct GraphEdge {
  int from = 0, to = 0, region = 0;
  double cost = 0;
  bool solved = false, removed = false;
  Plan plan;  // once solved
};

class TransitionGraph {
 public:
  static constexpr int kStart = 0, kGoal = 1;

  explicit TransitionGraph(std::vector<GraphNode> nodes) : nodes_(std::move(nodes)) {
    out_edges_.resize(nodes_.size());
  }

  void addEdge(GraphEdge edge) {
    out_edges_[edge.from].push_back(static_cast<int>(edges_.size()));
    edges_.push_back(std::move(edge));
  }
  const GraphNode& node(int i) const { return nodes_[i]; }
  int nodeCount() const { return static_cast<int>(nodes_.size()); }
  GraphEdge& edge(int i) { return edges_[i]; }
  const GraphEdge& edge(int i) const { return edges_[i]; }
  size_t edgeCount() const { return edges_.size(); }

  // The robot's state at `node` travelling through `region`, arriving or leaving: at a
  // transition the heading follows the direction of travel through it.
  RobotState stateAt(int node, int region, bool arriving) const;
  // The cheapest route from the start to the goal over the edges not removed (Dijkstra), as
  // edge indices in order; empty when there is none.
  std::vector<int> cheapestRoute() const;

 private:
  std::vector<GraphNode> nodes_;
  std::vector<GraphEdge> edges_;
  std::vector<std::vector<int>> out_edges_;
};

}  // namespace flatland::planning::internal
