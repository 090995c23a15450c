#pragma once
// Desk detection on the height slice (thesis 3.1.2) with tracking across map updates
// (docs/desks.md). The slice's occupied cells, less those whose voxel column below the band holds
// an occupied voxel (legs, cabinet and shelf fronts, walls), are closed morphologically; each
// 8-connected region of at least min_area_m2 is a desk candidate. A candidate is rejected as a
// cabinet or shelf when, among the observed columns in and around it, most are occupied below the
// band (a desk has free space below its top; unseen space is no evidence either way). Its polygon,
// through the cell centres (the true edge lies within half a cell of the outermost centre), is
// the oriented minimum-area rectangle when the region fills it, else the convex hull.
//
// Tracking: a region keeps the id of the previous desk it overlaps most; a region overlapping
// several previous desks takes the smallest (oldest) of their ids and the others are recorded as
// merged into it; a previous desk claimed by several regions (a split) goes to the one overlapping
// most the cells where its id was first given, then the largest overlap; a region without a
// previous desk takes back a lost id (one no region holds any more, gone or merged) whose last
// cells it overlaps by at least half of the smaller of the two, else a new id (a desk missed for
// some updates, or two desks joined for some updates through the closing and parted again, keep
// their ids; a merge that parts again is removed from merges()). Updates re-examine only the
// regions within reach of the cells a frame changed, with the same result as recompute().

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <octomap/OcTree.h>

#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/desk.hpp"

namespace coseek::perception {

struct DeskDetectorOptions {
  // Side of the closing's square structuring element (rounded to cells; 1 cell: no closing). Two
  // cells fill one-cell holes and gaps; desks closer than about three cells may join.
  double closing_kernel_m = 0.10;
  // Smallest desk: occupied, supported cells of the region.
  double min_area_m2 = 0.3;
  // Narrowest desk: the shorter side of the region's minimum-area rectangle (wall and partition
  // remnants are thinner).
  double min_width_m = 0.25;
  // The oriented rectangle is the polygon when region area / rectangle area reaches this; else
  // the convex hull.
  double rectangle_min_fill = 0.8;
  // Column below the band that must be free under a desk top (voxel centres in [min, max]).
  double column_min_z_m = 0.10;
  double column_max_z_m = 0.50;
  // A candidate is a cabinet or shelf when more than this fraction of its observed columns (and
  // those of the cells taken out next to it) are occupied.
  double cabinet_column_fraction = 0.5;
  // The top height is the median over the region's cells of their highest occupied voxel centre
  // between the band's bottom and the band's top plus this margin.
  double top_search_above_m = 0.10;
};

// Two tracked desks became one: `from_id` is gone, its cells belong to `into_id`.
struct DeskMerge {
  int from_id = 0;
  int into_id = 0;
  std::size_t update = 0;  // index of the update (0-based) in which they joined
};

struct DeskUpdateStats {
  bool full = false;                 // a full recomputation
  std::size_t dirty_cells = 0;       // cells whose inputs changed
  std::size_t cells_relabelled = 0;  // cells whose region was recomputed
  std::size_t regions_examined = 0;  // regions whose desk test ran
};

class DeskTracker {
 public:
  explicit DeskTracker(const DeskDetectorOptions& options = {});
  ~DeskTracker();
  DeskTracker(DeskTracker&&) noexcept;
  DeskTracker& operator=(DeskTracker&&) noexcept;
  DeskTracker(const DeskTracker&) = delete;
  DeskTracker& operator=(const DeskTracker&) = delete;

  // After one integration: `changes` are the voxel changes of that frame (VoxelMap::last_changes)
  // and `slice` has already been updated with them. Re-examines only the regions near changed
  // cells. When the slice's grid differs from the last one (the map grew), recomputes.
  const std::vector<Desk>& update(const mapping::HeightSlice& slice, const octomap::OcTree& tree,
                                  const std::vector<mapping::VoxelChange>& changes);
  const std::vector<Desk>& update(const mapping::HeightSlice& slice, const mapping::VoxelMap& map) {
    return update(slice, map.tree(), map.last_changes());
  }
  // Recomputes everything from the slice and the tree (after loading a map; the reference for
  // update()). Tracking continues across it.
  const std::vector<Desk>& recompute(const mapping::HeightSlice& slice,
                                     const octomap::OcTree& tree);

  // Current desks, sorted by id.
  [[nodiscard]] const std::vector<Desk>& desks() const;
  [[nodiscard]] const std::vector<DeskMerge>& merges() const;
  [[nodiscard]] const DeskUpdateStats& last_update() const;
  [[nodiscard]] const DeskDetectorOptions& options() const;
  // Desk id per slice cell (0: none), row-major over the slice grid: the region of each desk.
  [[nodiscard]] const std::vector<std::uint16_t>& desk_id_layer() const;
  [[nodiscard]] const geometry::Grid2& grid() const;

  // Clears the LabelMap's desk layer and writes each desk's id into the cells whose centre lies
  // inside its polygon (any grid: world coordinates).
  void write_to(mapping::LabelMap& label_map) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One detection without history (ids 1, 2, ... in the order of the regions' lowest cells).
[[nodiscard]] std::vector<Desk> detect_desks(const mapping::HeightSlice& slice,
                                             const octomap::OcTree& tree,
                                             const DeskDetectorOptions& options = {});

}  // namespace coseek::perception
