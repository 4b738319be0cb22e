#include "planning/astar_planner.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

namespace flatland::planning {
namespace {

constexpr int kStepCells = 3;  // primitive length in grid cells (0.15 m at 5 cm)
// Early-termination weight at aggressiveness 0 and 1, in units of the cheapest cost per
// metre: a timid robot still walks on unseen ground in its slow gait (2.5) and stops short of
// a stair flight (about 8), a bold one crosses terrain up to 20 times as costly.
constexpr double kMinPenaltyRatio = 3;
constexpr double kMaxPenaltyRatio = 20;
// A joystick line crosses obstacles and unmapped gaps up to this long to a virtual goal beyond.
constexpr double kMaxVirtualGoalGap_m = 1.0;
// Climbing off a start on a flight, the share of the footprint the map may have no tread for.
constexpr double kMaxMissingShareAtStart = 0.75;

struct Node {
  int ix, iy, bin, surface;
  float z;
  double g;
  int32_t parent;
  int32_t footprint;  // its terrain cost (PoseSlots' memo), -1 at the start
  Gait gait;
  Label label;
  double move_cost;
  double length;
};

// The search's slots by surface (grid.surfaceIndex) and heading: each surface the search
// reaches gets a block with a node slot per heading and a terrain-cost slot per footprint
// heading and gait kind (walking, climbing); -1 while empty. A dense index over the surfaces
// keeps neighbouring cells' slots close in memory, where hashing the poses scattered them
// over megabytes (the probes' cache misses were half of the search's own time).
class PoseSlots {
 public:
  PoseSlots(size_t surfaces, int bins, int footprint_bins)
      : block_of_(surfaces, -1), bins_(bins), footprint_bins_(footprint_bins) {}
  int32_t& node(size_t surface, int bin) { return slots_[block(surface) + bin]; }
  int32_t& footprint(size_t surface, int footprint_bin, bool climbing) {
    return slots_[block(surface) + bins_ + 2 * footprint_bin + (climbing ? 1 : 0)];
  }

 private:
  size_t block(size_t surface) {
    if (block_of_[surface] < 0) {
      block_of_[surface] = static_cast<int32_t>(slots_.size());
      slots_.resize(slots_.size() + bins_ + 2 * footprint_bins_, -1);
    }
    return static_cast<size_t>(block_of_[surface]);
  }
  std::vector<int32_t> block_of_;
  std::vector<int32_t> slots_;
  int bins_, footprint_bins_;
};

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The virtual goal of a joystick direction (JFR 2009 section 7): the farthest point within
// `horizon_m` along the line from `from_W` (the start, or its foot on an anchored line) where the
// robot could stand, found by walking the line cell by cell from the start's height (up or down at
// most a stair rise per cell, across obstacles and unmapped gaps shorter than kMaxVirtualGoalGap_m,
// so that a detour around a dumpster stays possible). A goal in a wall, off the map or at the
// start's height above a flight of stairs could never be reached, and the search spent its whole
// budget on it. The robot must fit there facing along the line (its footprint clear of walls).
std::optional<Eigen::Vector3d> virtualGoal(const TerrainGrid& grid, const RobotProfile& robot,
                                           const ExecutionCost& cost, const PrimitiveQuery& query,
                                           const Eigen::Vector3d& from_W,
                                           const Eigen::Vector2d& direction, double horizon_m) {
  const double heading_rad = std::atan2(direction.y(), direction.x());
  const double step_m = grid.resolution();
  const int steps = static_cast<int>(horizon_m / step_m + 1e-6);
  double z_m = from_W.z(), gap_m = 0;
  std::optional<Eigen::Vector3d> farthest;
  for (int k = 1; k <= steps && gap_m <= kMaxVirtualGoalGap_m; ++k) {
    const auto cell = grid.cellAt(from_W.head<2>() + k * step_m * direction);
    if (!cell) break;  // nothing further is mapped
    const int j = grid.surfaceNear(cell->ix, cell->iy, z_m, robot.max_stair_rise_m);
    const ColumnSurface* s = j >= 0 ? &grid.column(cell->ix, cell->iy)[j] : nullptr;
    const Eigen::Vector2d c = grid.centre(cell->ix, cell->iy);
    // Where the cheapest gait does not fit (a tread the map labelled level), the stair gait
    // may.
    auto fits = [&](const GaitProfile* gait) {
      return gait && gait->allows(s->label) && cost.evaluate(c, heading_rad, s->z_m, *gait);
    };
    // The walk follows the terrain's height where the robot cannot stand too: a tread mapped
    // narrower than its footprint still leads up to the next one.
    if (s) z_m = s->z_m;
    if (!s || !standable(*s, robot) || !query.allows(s->region) ||
        !(fits(robot.cheapestOn(s->label)) || fits(robot.find(Gait::kStairClimb)))) {
      gap_m += step_m;
      continue;
    }
    gap_m = 0;
    farthest = Eigen::Vector3d(c.x(), c.y(), z_m);
  }
  return farthest;
}

}  // namespace

double earlyTerminationWeight(double aggressiveness, double cheapest_cost_per_m) {
  const double a = std::clamp(aggressiveness, 0.0, 1.0);
  return (kMinPenaltyRatio + a * (kMaxPenaltyRatio - kMinPenaltyRatio)) * cheapest_cost_per_m;
}

double heuristicInflation(double aggressiveness) {
  return 1.0 + 2.0 * (1.0 - std::clamp(aggressiveness, 0.0, 1.0));
}

AStarPlanner::AStarPlanner(const Decomposition& terrain, const RobotProfile& robot,
                           const PlanningConfig& config)
    : terrain_(terrain),
      robot_(robot),
      config_(config),
      cost_(terrain.grid, robot, config.cost_weights) {
  auto resolve = [](const GaitProfile* profile, Label label) {
    if (!profile || !profile->allows(label)) return MoveGait{};
    return MoveGait{profile, profile->gait(), climbs(*profile)};
  };
  for (int l = 0; l < kLabelCount; ++l) {
    const auto label = static_cast<Label>(l);
    turn_gaits_[l] = resolve(robot.find(Gait::kTurnInPlace), label);
    move_gaits_[l] = {resolve(robot.cheapestOn(label), label),
                      resolve(robot.find(Gait::kStairClimb), label),
                      resolve(robot.find(Gait::kObstacleClimb), label)};
  }
}

// One search of AStarPlanner::plan: the lattice's moves, the open list, the nodes and the
// memoised terrain costs of the poses it reaches.
class AStarPlanner::Search {
 public:
  Search(const AStarPlanner& planner, const PrimitiveQuery& query, const Target& target,
         std::chrono::steady_clock::time_point started)
      : p_(planner),
        query_(query),
        grid_(planner.terrain_.grid),
        bins_(planner.config_.astar_theta_bins),
        bin_rad_(2 * M_PI / bins_),
        footprint_bins_(bins_ % 2 == 0 ? bins_ / 2 : bins_),
        target_(target),
        started_(started),
        slots_(grid_.surfaceCount(), bins_, footprint_bins_) {
    setLimits();
    straight_.resize(bins_);
    arc_.resize(bins_);
    for (int b = 0; b < bins_; ++b) {
      const double a = b * bin_rad_, mid = (b + 0.5) * bin_rad_;
      for (int k = 0; k <= kMaxGapCells; ++k) {
        const double cells = kStepCells + k;
        straight_[b][k] = Eigen::Vector2i(static_cast<int>(std::lround(cells * std::cos(a))),
                                          static_cast<int>(std::lround(cells * std::sin(a))));
        arc_[b][k] = Eigen::Vector2i(static_cast<int>(std::lround(cells * std::cos(mid))),
                                     static_cast<int>(std::lround(cells * std::sin(mid))));
      }
    }
    footprint_at_.resize(footprint_bins_);  // by footprint bin, centred in a cell
    for (int b = 0; b < footprint_bins_; ++b)
      for (const bool climbing : {false, true})
        footprint_at_[b][climbing] =
            p_.cost_.footprint(b * bin_rad_, Eigen::Vector2d(0.5, 0.5), climbing);
  }

  // Searches from the start pose (on surface `surface` of `cell`) until the target is
  // reached, the budget is spent or nothing is left open.
  void run(const GridCell& cell, int surface);
  // The plan to the target, or the best partial plan (section 7) when it was not reached.
  Plan plan() const;

 private:
  void setLimits();
  // Opens or improves the successors of node `current` by the five lattice moves.
  void expand(int32_t current);
  // The gait (and the memo of its terrain cost) that can make the move onto surface `j` of
  // column (jx, jy) at `bin`: walking within a step, else climbing; none if no gait can.
  // `from_start`: n is where the robot starts, where its own height counts too.
  std::pair<const MoveGait*, int32_t> gaitFor(const Node& n, int jx, int jy, int j, int bin,
                                              bool turn, const ColumnSurface& t, bool from_start);
  // The memo index of the terrain cost of a walking or climbing footprint on surface j of
  // column (ix, iy) at `bin`, at height z_m; evaluated() appends one unmemoised.
  int32_t footprintOf(int ix, int iy, int j, int bin, bool climbing, double z_m);
  int32_t evaluated(int ix, int iy, int bin, bool climbing, double z_m, double max_missing_share);
  Eigen::Vector3d positionOf(const Node& n) const {
    const Eigen::Vector2d c = grid_.centre(n.ix, n.iy);
    return Eigen::Vector3d(c.x(), c.y(), n.z);
  }
  double distanceToTarget(const Eigen::Vector3d& p) const {
    return (target_.point_W.head<2>() - p.head<2>()).norm() + std::abs(target_.point_W.z() - p.z());
  }
  int footprintBin(int bin) const { return bin % footprint_bins_; }

  static constexpr double kImpossible = std::numeric_limits<double>::infinity();
  const AStarPlanner& p_;
  const PrimitiveQuery& query_;
  const TerrainGrid& grid_;
  const int bins_;
  const double bin_rad_;
  const int footprint_bins_;
  const Target target_;
  const std::chrono::steady_clock::time_point started_;
  double heuristic_per_m_ = 0, inflation_ = 1, penalty_per_m_ = 0;
  size_t max_expansions_ = 0;
  // By heading bin, a move's displacement in cells: [0] the move's, [k] k cells longer, to
  // land across a gap of k unmapped columns (at stair risers and landing edges).
  using Reach = std::array<Eigen::Vector2i, kMaxGapCells + 1>;
  std::vector<Reach> straight_, arc_;
  std::vector<std::array<Footprint, 2>> footprint_at_;  // walking, climbing
  // Nodes and whether each is closed, apart: the closed test of every move's successor
  // missed the cache in nodes of tens of bytes.
  std::vector<Node> nodes_;
  std::vector<uint8_t> closed_;
  // Terrain under a footprint by pose, the heading modulo a half turn when the bins allow,
  // and its weighted cost per metre alone (infinite where the robot cannot stand), which is
  // all the search reads.
  std::vector<std::optional<FootprintCost>> footprints_;
  std::vector<double> terrain_per_m_;
  PoseSlots slots_;
  using Entry = std::pair<double, int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open_;
  int32_t goal_node_ = -1, best_partial_ = 0;
  size_t expansions_ = 0;
};

StatusOr<std::pair<GridCell, int>> AStarPlanner::startOf(const PlanRequest& request) const {
  const TerrainGrid& grid = terrain_.grid;
  if (!request.start.position_W.allFinite() || !std::isfinite(request.start.theta_rad))
    return invalidArgument("plan: the start pose is not finite");
  const auto standing = standingSurface(grid, robot_, request.start.position_W);
  if (!standing)
    return failedPrecondition("plan: the start is not on mapped terrain the robot can stand on");
  return std::pair{standing->cell, standing->index};
}

StatusOr<AStarPlanner::Target> AStarPlanner::targetOf(const PrimitiveQuery& query) const {
  // The goal point, or a virtual goal ahead along the joystick direction (when the line has
  // no ground to stand on, the horizon point, approached as far as it can be).
  const PlanRequest& request = query.request;
  Target target{request.goal_W, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  if (request.direction) {
    if (!(request.direction->norm() > 0))
      return invalidArgument("plan: the joystick direction is zero");
    target.line_direction = request.direction->normalized();
    target.line_origin_W = request.line_origin_W.value_or(request.start.position_W.head<2>());
    // The start's foot on the line, at the start's height.
    Eigen::Vector3d from_W = request.start.position_W;
    from_W.head<2>() = target.line_origin_W +
                       (from_W.head<2>() - target.line_origin_W).dot(target.line_direction) *
                           target.line_direction;
    target.point_W = from_W;
    target.point_W.head<2>() += config_.line_horizon_m * target.line_direction;
    if (const auto goal = virtualGoal(terrain_.grid, robot_, cost_, query, from_W,
                                      target.line_direction, config_.line_horizon_m))
      target.point_W = *goal;
  }
  if (!target.point_W.allFinite()) return invalidArgument("plan: the goal is not finite");
  return target;
}

StatusOr<Eigen::Vector3d> AStarPlanner::lineGoal(const PrimitiveQuery& query) const {
  if (!query.request.direction) return invalidArgument("plan: a line goal needs a direction");
  ASSIGN_OR_RETURN(const Target target, targetOf(query));
  return target.point_W;
}

void AStarPlanner::Search::setLimits() {
  // The cheapest cost per metre on any terrain the search may use keeps the straight-line
  // heuristic admissible (on unlabelled terrain: the slow walk, not the fast one).
  double cheapest = std::numeric_limits<double>::infinity();
  for (const Region& region : p_.terrain_.regions) {
    if (!query_.allows(region.id)) continue;
    for (const auto& g : p_.robot_.gaits) {
      if (g.gait() != Gait::kTurnInPlace && g.allows(region.label))
        cheapest = std::min(cheapest, g.cost_per_m);
    }
  }
  if (!std::isfinite(cheapest)) cheapest = 1;
  const double aggressiveness = query_.request.aggressiveness;
  heuristic_per_m_ = p_.cost_.weight(6) * cheapest;
  inflation_ = heuristicInflation(aggressiveness);
  penalty_per_m_ = earlyTerminationWeight(aggressiveness, cheapest);
  max_expansions_ = static_cast<size_t>(p_.config_.astar_max_expansions *
                                        (0.25 + 0.75 * std::clamp(aggressiveness, 0.0, 1.0)));
}

void AStarPlanner::Search::run(const GridCell& cell, int surface) {
  const PlanRequest& request = query_.request;
  const double max_ms = p_.config_.max_planning_time_ms;
  // Under half a stair rise: a goal on a tread is reached on that tread, not the one below.
  const double goal_height_tolerance_m = 0.5 * p_.robot_.max_stair_rise_m;
  const ColumnSurface& s0 = grid_.column(cell.ix, cell.iy)[surface];
  const int start_bin =
      static_cast<int>(std::lround(wrapAngle(request.start.theta_rad) / bin_rad_) + bins_) % bins_;
  nodes_.push_back(
      {cell.ix, cell.iy, start_bin, surface, s0.z_m, 0, -1, -1, Gait::kSlowWalk, s0.label, 0, 0});
  closed_.push_back(false);
  slots_.node(grid_.surfaceIndex(cell.ix, cell.iy, surface), start_bin) = 0;
  open_.push({inflation_ * heuristic_per_m_ * distanceToTarget(positionOf(nodes_[0])), 0});
  double best_partial_score = penalty_per_m_ * distanceToTarget(positionOf(nodes_[0]));
  while (!open_.empty()) {
    const int32_t current = open_.top().second;
    open_.pop();
    if (closed_[current]) continue;
    closed_[current] = true;
    const Node& n = nodes_[current];
    const Eigen::Vector3d p = positionOf(n);
    const double remaining = distanceToTarget(p);
    const bool heading_ok =
        !query_.goal_theta_rad ||
        std::abs(wrapAngle(n.bin * bin_rad_ - *query_.goal_theta_rad)) <= bin_rad_;
    if ((target_.point_W.head<2>() - p.head<2>()).norm() <= request.goal_tolerance_m &&
        std::abs(target_.point_W.z() - p.z()) <= goal_height_tolerance_m && heading_ok) {
      goal_node_ = current;
      break;
    }
    if (const double score = n.g + penalty_per_m_ * remaining; score < best_partial_score) {
      best_partial_score = score;
      best_partial_ = current;
    }
    if (++expansions_ > max_expansions_) break;
    if ((expansions_ & 255) == 0 &&
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started_)
                .count() > max_ms)
      break;
    expand(current);
  }
}

std::pair<const AStarPlanner::MoveGait*, int32_t> AStarPlanner::Search::gaitFor(
    const Node& n, int jx, int jy, int j, int bin, bool turn, const ColumnSurface& t,
    bool from_start) {
  const auto& gaits = p_.move_gaits_[static_cast<int>(t.label)];
  const MoveGait* candidates[3] = {nullptr, nullptr, nullptr};
  if (turn) {
    candidates[0] = &p_.turn_gaits_[static_cast<int>(t.label)];
  } else {
    // The base's height is its feet's: more than a step from the surface the map puts the
    // robot on (its feet on the treads before a flight's top, the map's edge a cell off), it
    // climbs off the start. A walk out of a climb starts where a walking body may stand (its
    // centre off the flight's top edge), not a cell onto the landing.
    const double max_step_m = p_.robot_.max_step_m;
    if (std::abs(t.z_m - n.z) <= max_step_m &&
        (from_start ? std::abs(t.z_m - query_.request.start.position_W.z()) <= max_step_m
                    : std::isfinite(
                          terrain_per_m_[footprintOf(n.ix, n.iy, n.surface, n.bin, false, n.z)])))
      candidates[0] = &gaits[0];
    candidates[1] = &gaits[1];
    candidates[2] = &gaits[2];
  }
  for (const MoveGait* candidate : candidates) {
    if (!candidate || !candidate->profile) continue;
    const int32_t index = from_start && candidate->climbing && t.label == Label::kStairs
                              // The robot stands on the flight there: where the map has no tread
                              // under it is the map's gap (tread edges behind their risers, or seen
                              // at a grazing angle), not the world's.
                              ? evaluated(jx, jy, bin, true, t.z_m, kMaxMissingShareAtStart)
                              : footprintOf(jx, jy, j, bin, candidate->climbing, t.z_m);
    if (std::isfinite(terrain_per_m_[index])) return {candidate, index};
  }
  return {nullptr, -1};
}

int32_t AStarPlanner::Search::evaluated(int ix, int iy, int bin, bool climbing, double z_m,
                                        double max_missing_share) {
  footprints_.push_back(p_.cost_.evaluateTerrain(
      {ix, iy}, footprint_at_[footprintBin(bin)][climbing], z_m, climbing, max_missing_share));
  terrain_per_m_.push_back(footprints_.back() ? footprints_.back()->weighted : kImpossible);
  return static_cast<int32_t>(footprints_.size() - 1);
}

int32_t AStarPlanner::Search::footprintOf(int ix, int iy, int j, int bin, bool climbing,
                                          double z_m) {
  // The terrain under a pose depends on the pose and on whether the gait climbs only, and a
  // footprint facing the other way covers the same rectangle: up to five moves and two
  // headings share one evaluation.
  int32_t& memo = slots_.footprint(grid_.surfaceIndex(ix, iy, j), footprintBin(bin), climbing);
  if (memo < 0) memo = evaluated(ix, iy, bin, climbing, z_m, ExecutionCost::kMaxMissingShare);
  return memo;
}

void AStarPlanner::Search::expand(int32_t current) {
  const Node n = nodes_[current];
  const Eigen::Vector3d p = positionOf(n);
  const PlanRequest& request = query_.request;
  struct Move {
    int bin;
    const Reach* reach;  // none: a turn in place
  };
  const Move moves[5] = {{n.bin, &straight_[n.bin]},
                         {(n.bin + 1) % bins_, &arc_[n.bin]},
                         {(n.bin + bins_ - 1) % bins_, &arc_[(n.bin + bins_ - 1) % bins_]},
                         {(n.bin + 1) % bins_, nullptr},
                         {(n.bin + bins_ - 1) % bins_, nullptr}};
  // Turned in place, the robot is still where it started.
  const bool at_start =
      n.ix == nodes_[0].ix && n.iy == nodes_[0].iy && n.surface == nodes_[0].surface;
  for (const Move& move : moves) {
    const bool turn = !move.reach;
    int jx = n.ix, jy = n.iy, j = n.surface;
    if (!turn) {
      // The move's cell, or past columns with nowhere to stand (unmapped, or a riser's face
      // at a stair's edge) and nothing higher than a stair rise, onto the first where the
      // robot can.
      for (const Eigen::Vector2i& d : *move.reach) {
        jx = n.ix + d.x(), jy = n.iy + d.y();
        j = grid_.surfaceNear(jx, jy, n.z, p_.robot_.max_stair_rise_m);
        if (j >= 0 && standable(grid_.column(jx, jy)[j], p_.robot_)) break;
        j = -1;
        const auto obstacles = grid_.obstacles(jx, jy);
        if (!grid_.contains(jx, jy) ||
            std::any_of(obstacles.begin(), obstacles.end(), [&](const ColumnObstacle& o) {
              return o.top_m > n.z + p_.robot_.max_stair_rise_m;
            }))
          break;
      }
    }
    if (j < 0) continue;
    const ColumnSurface& t = grid_.column(jx, jy)[j];
    if (!standable(t, p_.robot_) || !query_.allows(t.region)) continue;
    const size_t surface = grid_.surfaceIndex(jx, jy, j);
    if (const int32_t known = slots_.node(surface, move.bin); known >= 0 && closed_[known])
      continue;
    const auto [gait, footprint] = gaitFor(n, jx, jy, j, move.bin, turn, t, at_start);
    if (!gait) continue;
    const Eigen::Vector3d q(grid_.centre(jx, jy).x(), grid_.centre(jx, jy).y(), t.z_m);
    const double length = (q - p).norm();
    double move_cost =
        length * (terrain_per_m_[footprint] + p_.cost_.weight(6) * gait->profile->cost_per_m) +
        bin_rad_ * gait->profile->turn_cost_per_rad * (move.bin == n.bin ? 0 : 1);
    if (request.direction) {
      const Eigen::Vector2d offset = q.head<2>() - target_.line_origin_W;
      const Eigen::Vector2d& line = target_.line_direction;
      const double lateral = std::abs(line.x() * offset.y() - line.y() * offset.x());
      move_cost += p_.config_.line_following_weight * lateral * std::max(length, bin_rad_ * 0.1);
    }
    const double g = n.g + move_cost;
    int32_t& slot = slots_.node(surface, move.bin);
    const bool fresh = slot < 0;
    if (fresh) slot = static_cast<int32_t>(nodes_.size());
    const int32_t node = slot;
    if (!fresh) {
      Node& old = nodes_[node];
      if (closed_[node] || old.g <= g) continue;
      old.g = g, old.parent = current, old.footprint = footprint, old.gait = gait->gait;
      old.label = t.label, old.move_cost = move_cost, old.length = length;
    } else {
      nodes_.push_back({jx, jy, move.bin, j, t.z_m, g, current, footprint, gait->gait, t.label,
                        move_cost, length});
      closed_.push_back(false);
    }
    open_.push({g + inflation_ * heuristic_per_m_ * distanceToTarget(q), node});
  }
}

Plan AStarPlanner::Search::plan() const {
  Plan plan;
  plan.planner = "astar";
  plan.expansions = expansions_;
  plan.reached_goal = goal_node_ >= 0;
  std::vector<int32_t> chain;
  for (int32_t k = plan.reached_goal ? goal_node_ : best_partial_; k >= 0; k = nodes_[k].parent)
    chain.push_back(k);
  std::reverse(chain.begin(), chain.end());
  std::vector<RobotState> states;
  std::vector<Gait> gaits;
  std::vector<Label> labels;
  std::vector<double> costs;
  std::vector<CostFeatures> features;
  for (int32_t k : chain) {
    const Node& n = nodes_[k];
    states.push_back({positionOf(n), wrapAngle(n.bin * bin_rad_)});
    gaits.push_back(n.gait);
    labels.push_back(n.label);
    costs.push_back(n.move_cost);
    CostFeatures f{};
    if (n.footprint >= 0)
      f = p_.cost_.withGait(*footprints_[n.footprint], *p_.robot_.find(n.gait)).features;
    for (double& v : f) v *= n.length;
    features.push_back(f);
  }
  states.front() = query_.request.start;
  plan.segments = segmentsFrom(states, gaits, labels, costs, features);
  for (const auto& s : plan.segments) plan.cost += s.cost;
  plan.planning_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started_)
          .count();
  return plan;
}

StatusOr<Plan> AStarPlanner::plan(const PrimitiveQuery& query) const {
  const auto started = std::chrono::steady_clock::now();
  ASSIGN_OR_RETURN(const auto start, startOf(query.request));
  ASSIGN_OR_RETURN(const Target target, targetOf(query));
  Search search(*this, query, target, started);
  search.run(start.first, start.second);
  return search.plan();
}

std::vector<PlanSegment> segmentsFrom(const std::vector<RobotState>& states,
                                      const std::vector<Gait>& gaits,
                                      const std::vector<Label>& labels,
                                      const std::vector<double>& costs,
                                      const std::vector<CostFeatures>& features) {
  std::vector<PlanSegment> segments;
  for (size_t i = 1; i < states.size(); ++i) {
    if (segments.empty() || segments.back().gait != gaits[i] ||
        segments.back().terrain != labels[i]) {
      PlanSegment segment;
      segment.gait = gaits[i];
      segment.terrain = labels[i];
      segment.waypoints.push_back(states[i - 1]);
      segments.push_back(std::move(segment));
    }
    PlanSegment& s = segments.back();
    s.waypoints.push_back(states[i]);
    s.cost += costs[i];
    s.length_m += (states[i].position_W - states[i - 1].position_W).norm();
    for (int k = 0; k < kCostFeatureCount; ++k) s.features[k] += features[i][k];
  }
  return segments;
}

}  // namespace flatland::planning
