#pragma once
// Detection against scene ground truth (`coseek bench detect`, docs/detect_bench.md): desks
// matched one to one by polygon IoU, id switches of the tracked desks over a sequence, and
// frontier cells against reference frontiers. World frame, metres.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coseek/datasets/scene_truth.hpp"
#include "coseek/geometry/grid2.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/perception/desk.hpp"
#include "coseek/perception/desk_detector.hpp"

namespace coseek::datasets {

// Intersection over union of two simple polygons (either orientation; CGAL exact Boolean
// operations). 0 when either is degenerate.
[[nodiscard]] double polygon_iou(const std::vector<Eigen::Vector2d>& a,
                                 const std::vector<Eigen::Vector2d>& b);

struct DeskMatch {
  int truth_id = 0;
  int detected_id = 0;
  double iou = 0.0;
  double centroid_error_m = 0.0;  // between the polygons' area centroids
  double height_error_m = 0.0;    // |detected top - true top|
};

struct DeskEvaluation {
  std::size_t truth_desks = 0;
  std::size_t detected_desks = 0;
  std::vector<DeskMatch> matches;          // by truth id
  [[nodiscard]] double precision() const;  // matches / detected (1 when none detected)
  [[nodiscard]] double recall() const;     // matches / truth (1 when no truth desk)
  [[nodiscard]] double mean_iou() const;   // over the matches (0 when none)
  [[nodiscard]] double mean_centroid_error_m() const;
  [[nodiscard]] double mean_height_error_m() const;
};

// Pairs with IoU >= min_iou matched greedily by decreasing IoU (ties: smaller truth id, then
// smaller detected id), each desk at most once.
[[nodiscard]] DeskEvaluation evaluate_desks(const std::vector<perception::Desk>& detected,
                                            const SceneTruth& truth, double min_iou = 0.5);

// Id switches of tracked desks over a sequence. After each update, a truth desk's tracked id is
// the detected desk holding most of the cells whose centre lies in its polygon (desk_id_layer),
// provided at least min_share of that detected desk's cells lie there (the detection is mostly on
// this desk). A switch is a change from one id to another that the tracker's merges do not
// explain (an id merged, directly or through a chain, into the new one). Losing a desk (no id) is
// no switch; finding it again under another id is.
struct DeskIdSwitch {
  std::size_t update = 0;  // 0-based index of the observe() call
  int truth_id = 0;
  int from_id = 0;
  int to_id = 0;
};

class DeskIdSwitchCounter {
 public:
  explicit DeskIdSwitchCounter(const SceneTruth& truth, double min_share = 0.5);
  void observe(const perception::DeskTracker& tracker);

  [[nodiscard]] std::size_t switches() const { return switches_; }
  [[nodiscard]] const std::vector<DeskIdSwitch>& events() const { return events_; }
  // The switches whose two ids the tracker has merged since (by the last observe()): a desk seen
  // in pieces whose largest piece changed before the pieces joined.
  [[nodiscard]] bool merged_later(const DeskIdSwitch& e) const;
  [[nodiscard]] std::size_t switches_not_merged_later() const;
  // Merges seen in the tracker (partial desks that joined).
  [[nodiscard]] std::size_t merges() const { return merges_seen_; }

 private:
  void rebuild(const geometry::Grid2& grid);

  SceneTruth truth_;
  double min_share_ = 0.5;
  geometry::Grid2 grid_;
  std::vector<std::vector<std::uint32_t>> cells_;  // per truth desk
  std::vector<int> current_;                       // per truth desk, 0 = none yet
  std::size_t switches_ = 0;
  std::size_t merges_seen_ = 0;
  std::size_t updates_ = 0;
  std::vector<DeskIdSwitch> events_;
  std::vector<perception::DeskMerge> merges_;  // as of the last observe()
};

struct FrontierEvaluation {
  std::size_t detected_cells = 0;
  std::size_t reference_cells = 0;
  std::size_t detected_near_reference = 0;  // detected cells with a reference cell in reach
  std::size_t reference_near_detected = 0;
  [[nodiscard]] double precision() const;  // 1 when nothing detected
  [[nodiscard]] double recall() const;     // 1 when no reference cell
};

// Frontier cells of `detected` (on `grid`) against `reference` (on `reference_grid`); a cell is
// matched when a cell of the other set lies within tolerance_m of its centre (Chebyshev
// distance between cell centres, world metres).
[[nodiscard]] FrontierEvaluation evaluate_frontiers(const geometry::Grid2& grid,
                                                    const std::vector<mapping::Frontier>& detected,
                                                    const geometry::Grid2& reference_grid,
                                                    const std::vector<mapping::Frontier>& reference,
                                                    double tolerance_m);

}  // namespace coseek::datasets
