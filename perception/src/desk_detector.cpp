#include "coseek/perception/desk_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "coseek/core/error.hpp"
#include "coseek/mapping/octree_columns.hpp"
#include "desk_polygon.hpp"

namespace coseek::perception {

namespace {

using geometry::Cell;
using geometry::Grid2;
using mapping::VoxelChange;
using mapping::VoxelState;

constexpr int kKeyOffset = mapping::kOcTreeKeyOffset;

// Key range of the voxels whose centre height lies in [min_z, max_z].
int key_at_or_above(double z_m, double res) {
  return static_cast<int>(std::ceil(z_m / res - 0.5 - 1e-9)) + kKeyOffset;
}
int key_at_or_below(double z_m, double res) {
  return static_cast<int>(std::floor(z_m / res - 0.5 + 1e-9)) + kKeyOffset;
}

// An inclusive box of cells.
struct Box {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  [[nodiscard]] bool empty() const { return x1 < x0 || y1 < y0; }
};

Box grow(const Box& b, int margin, const Grid2& g) {
  return {std::max(0, b.x0 - margin), std::max(0, b.y0 - margin),
          std::min(g.width - 1, b.x1 + margin), std::min(g.height - 1, b.y1 + margin)};
}

}  // namespace

struct DeskTracker::Impl {
  struct Region {
    std::vector<std::uint32_t> cells;  // ascending
    bool alive = false;
    int desk_id = 0;  // 0: not a desk
    Desk desk;
  };

  DeskDetectorOptions options;
  bool initialised = false;
  Grid2 grid;
  double voxel_res = 0.0;
  int kernel_cells = 2;  // side of the closing's square structuring element
  int radius_cells = 1;  // how far one dilation or erosion reaches
  // Voxel key heights.
  int kz_band_min = 0, kz_band_max = -1;  // the slice's band
  int kz_top_max = -1;                    // highest layer searched for the top
  int kz_col_min = 0, kz_col_max = -1;    // the column that must be free below a desk
  int layers = 0;                         // kz_band_min .. kz_top_max

  // Per cell (Grid2 index).
  std::vector<std::uint16_t> layer_occupied;  // cells x layers: occupied voxels per layer
  std::vector<std::int32_t> column_occupied;
  std::vector<std::int32_t> column_observed;
  std::vector<std::uint8_t> band_occupied;  // the slice's occupied mask, as last seen
  std::vector<std::uint8_t> mask;           // closing of (band occupied and not blocked)
  std::vector<std::int32_t> label;
  std::vector<std::uint16_t> desk_layer;
  std::vector<std::uint8_t> flag;  // scratch, all zero between uses
  std::vector<std::uint8_t> dirty_flag;

  // A desk id that no region holds any more, with the cells it last held (ascending): a region
  // that appears there again takes the id back.
  struct LostDesk {
    int id = 0;
    std::vector<std::uint32_t> cells;
  };
  // The cells and desk ids (0: none) of destroyed regions.
  using DestroyedRegions = std::vector<std::pair<std::vector<std::uint32_t>, int>>;

  std::vector<Region> regions;
  std::vector<int> free_regions;
  std::vector<LostDesk> lost;  // ascending id
  // Per id, the cells of the region it was first given to (ascending): when a desk's region
  // splits, the id stays with the part where it was first seen.
  std::vector<std::vector<std::uint32_t>> birth_cells;
  std::vector<Desk> desks;
  std::vector<DeskMerge> merges;
  DeskUpdateStats stats;
  int next_id = 1;
  std::size_t update_index = 0;

  explicit Impl(const DeskDetectorOptions& o) : options(o) {
    if (!(o.min_area_m2 >= 0.0) || !(o.closing_kernel_m >= 0.0)) {
      throw Error("desk detector: min_area_m2 and closing_kernel_m must not be negative");
    }
    if (!(o.column_max_z_m >= o.column_min_z_m)) {
      throw Error("desk detector: column_max_z_m must not be below column_min_z_m");
    }
  }

  [[nodiscard]] bool blocked(std::size_t i) const { return column_occupied[i] > 0; }

  // The grid cell of voxel column (kx, ky); false when outside the grid (as HeightSlice).
  bool cell_of_column(int kx, int ky, std::size_t& index) const {
    return mapping::column_cell(grid, voxel_res, kx, ky, index);
  }

  void setup(const mapping::HeightSlice& slice, const octomap::OcTree& tree) {
    grid = slice.grid();
    voxel_res = tree.getResolution();
    kernel_cells =
        std::max(1, static_cast<int>(std::lround(options.closing_kernel_m / grid.resolution)));
    radius_cells = kernel_cells / 2;
    kz_band_min = slice.band_key_min();
    kz_band_max = slice.band_key_max();
    kz_top_max =
        std::max(kz_band_max,
                 key_at_or_below(slice.options().max_z_m + options.top_search_above_m, voxel_res));
    kz_col_min = key_at_or_above(options.column_min_z_m, voxel_res);
    kz_col_max = key_at_or_below(options.column_max_z_m, voxel_res);
    layers = std::max(0, kz_top_max - kz_band_min + 1);
    const std::size_t n = grid.size();
    layer_occupied.assign(n * static_cast<std::size_t>(layers), 0);
    column_occupied.assign(n, 0);
    column_observed.assign(n, 0);
    band_occupied.assign(n, 0);
    mask.assign(n, 0);
    label.assign(n, -1);
    flag.assign(n, 0);
    dirty_flag.assign(n, 0);
    regions.clear();
    free_regions.clear();
    initialised = true;
  }

  // Per-cell voxel counts from the tree's leaves (as HeightSlice::recompute).
  void count_from_tree(const octomap::OcTree& tree) {
    std::fill(layer_occupied.begin(), layer_occupied.end(), 0);
    std::fill(column_occupied.begin(), column_occupied.end(), 0);
    std::fill(column_observed.begin(), column_observed.end(), 0);
    const int kz_lo = std::min(kz_col_min, kz_band_min);
    const int kz_hi = std::max(kz_col_max, kz_top_max);
    mapping::for_each_leaf_column(tree, grid, voxel_res, kz_lo, kz_hi,
                                  [&](std::size_t i, int z_from, int z_to, bool occ) {
                                    for (int kz = z_from; kz <= z_to; ++kz) {
                                      apply_voxel(i, kz, VoxelState::kUnknown,
                                                  occ ? VoxelState::kOccupied : VoxelState::kFree);
                                    }
                                  });
  }

  // Applies one voxel's state change to the counts of cell i.
  void apply_voxel(std::size_t i, int kz, VoxelState before, VoxelState after) {
    const int d_occ = (after == VoxelState::kOccupied) - (before == VoxelState::kOccupied);
    if (kz >= kz_band_min && kz <= kz_top_max && d_occ != 0) {
      std::uint16_t& v = layer_occupied[i * layers + (kz - kz_band_min)];
      v = static_cast<std::uint16_t>(v + d_occ);
    }
    if (kz >= kz_col_min && kz <= kz_col_max) {
      column_occupied[i] += d_occ;
      column_observed[i] += (after != VoxelState::kUnknown) - (before != VoxelState::kUnknown);
    }
  }

  // The closing's input: occupied in the band, nothing occupied in the column below.
  [[nodiscard]] std::uint8_t input(std::size_t i) const {
    return band_occupied[i] && !blocked(i) ? 1 : 0;
  }

  // Closing of the input over `box`, reading the input within 2r of it (so these cells get the
  // full grid's result). Cells whose value changed go to `changed`.
  void close_window(const Box& box, std::vector<std::uint32_t>& changed) {
    const int r = radius_cells;
    const Box in = grow(box, 2 * r, grid);
    const int w = in.x1 - in.x0 + 1, h = in.y1 - in.y0 + 1;
    cv::Mat src(h, w, CV_8U);
    for (int y = 0; y < h; ++y) {
      std::uint8_t* row = src.ptr<std::uint8_t>(y);
      const std::size_t i0 = grid.index({in.x0, in.y0 + y});
      for (int x = 0; x < w; ++x) row[x] = input(i0 + x);
    }
    cv::Mat dst;
    if (kernel_cells > 1) {
      // Dilation, then erosion with the reflected element (a true closing for even sizes too).
      const int k = kernel_cells, a = k / 2;
      const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {k, k});
      cv::Mat dilated;
      cv::dilate(src, dilated, kernel, {a, a});
      cv::erode(dilated, dst, kernel, {k - 1 - a, k - 1 - a});
    } else {
      dst = src;
    }
    for (int y = box.y0; y <= box.y1; ++y) {
      const std::uint8_t* row = dst.ptr<std::uint8_t>(y - in.y0);
      for (int x = box.x0; x <= box.x1; ++x) {
        const std::size_t i = grid.index({x, y});
        const std::uint8_t v = row[x - in.x0] != 0 ? 1 : 0;
        if (v != mask[i]) {
          mask[i] = v;
          changed.push_back(static_cast<std::uint32_t>(i));
        }
      }
    }
  }

  int new_region() {
    if (!free_regions.empty()) {
      const int r = free_regions.back();
      free_regions.pop_back();
      return r;
    }
    regions.emplace_back();
    return static_cast<int>(regions.size()) - 1;
  }

  void destroy_region(int r, DestroyedRegions& old) {
    Region& reg = regions[r];
    for (std::uint32_t i : reg.cells) label[i] = -1;
    old.emplace_back(std::move(reg.cells), reg.desk_id);
    reg = Region{};
    free_regions.push_back(r);
  }

  // 8-connected flood fill over `mask` from cell `seed` (unlabelled, in the mask).
  int fill_region(std::uint32_t seed, std::vector<std::uint32_t>& stack) {
    const int r = new_region();
    Region& reg = regions[r];
    reg.alive = true;
    stack.clear();
    stack.push_back(seed);
    label[seed] = r;
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      reg.cells.push_back(i);
      const Cell c = grid.cell_at(i);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell n{c.x + dx, c.y + dy};
          if (!grid.contains(n)) continue;
          const std::size_t j = grid.index(n);
          if (mask[j] && label[j] < 0) {
            label[j] = r;
            stack.push_back(static_cast<std::uint32_t>(j));
          }
        }
      }
    }
    std::sort(reg.cells.begin(), reg.cells.end());
    return r;
  }

  // The desk test and geometry of one region; false when it is not a desk.
  bool evaluate(const Region& reg, Desk& desk) {
    const double cell_area = grid.resolution * grid.resolution;
    const double area = static_cast<double>(reg.cells.size()) * cell_area;
    if (area < options.min_area_m2 || reg.cells.empty()) return false;
    // Columns below: taken-out neighbours (blocked) against observed neighbours and cells.
    std::size_t blocked_ring = 0, observed_ring = 0;
    std::vector<std::uint32_t> ring;
    for (std::uint32_t i : reg.cells) {
      const Cell c = grid.cell_at(i);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell n{c.x + dx, c.y + dy};
          if (!grid.contains(n)) continue;
          const std::size_t j = grid.index(n);
          if (label[j] == label[i] || flag[j]) continue;
          flag[j] = 1;
          ring.push_back(static_cast<std::uint32_t>(j));
          if (column_observed[j] > 0) ++observed_ring;
          if (blocked(j)) ++blocked_ring;
        }
      }
    }
    for (std::uint32_t j : ring) flag[j] = 0;
    std::size_t observed_inside = 0;
    for (std::uint32_t i : reg.cells) {
      observed_inside += column_observed[i] > 0;
      blocked_ring += blocked(i);  // legs
    }
    const std::size_t evidence = observed_ring + observed_inside;
    const double blocked_fraction =
        evidence > 0 ? static_cast<double>(blocked_ring) / static_cast<double>(evidence) : 0.0;
    if (blocked_fraction > options.cabinet_column_fraction) return false;

    // Top height: median of the cells' highest occupied layer.
    std::vector<int> tops;
    tops.reserve(reg.cells.size());
    for (std::uint32_t i : reg.cells) {
      const std::uint16_t* l = &layer_occupied[static_cast<std::size_t>(i) * layers];
      for (int k = layers - 1; k >= 0; --k) {
        if (l[k] > 0) {
          tops.push_back(k);
          break;
        }
      }
    }
    if (tops.empty()) return false;
    std::nth_element(tops.begin(), tops.begin() + tops.size() / 2, tops.end());
    const int top_layer = tops[tops.size() / 2];
    desk.top_height_m = (kz_band_min + top_layer - kKeyOffset + 0.5) * voxel_res;

    const RegionPolygon poly = fit_region_polygon(grid, reg.cells, options.rectangle_min_fill);
    if (poly.polygon.empty() || poly.width_m < options.min_width_m) return false;
    desk.polygon = poly.polygon;
    // The top surface: the region and the taken-out top cells (legs) inside its polygon.
    std::size_t legs = 0;
    for (std::uint32_t j : ring) {
      if (band_occupied[j] && blocked(j) &&
          near_polygon(desk.polygon, grid.center_of(grid.cell_at(j)), 0.5 * grid.resolution)) {
        ++legs;
      }
    }
    desk.area_m2 = area + static_cast<double>(legs) * cell_area;
    desk.confidence = std::min(1.0, poly.fill) * (1.0 - blocked_fraction);
    return true;
  }

  // Cells two ascending lists have in common.
  [[nodiscard]] static std::size_t common_cells(const std::vector<std::uint32_t>& a,
                                                const std::vector<std::uint32_t>& b) {
    if (a.empty() || b.empty() || a.back() < b.front() || b.back() < a.front()) return 0;
    std::size_t n = 0;
    for (auto i = a.begin(), j = b.begin(); i != a.end() && j != b.end();) {
      if (*i < *j) {
        ++i;
      } else if (*j < *i) {
        ++j;
      } else {
        ++n;
        ++i;
        ++j;
      }
    }
    return n;
  }

  // The id of a new desk region (cells ascending): the lost id whose cells it overlaps most, when
  // the overlap is at least half of the smaller of the two (ties: the smaller id), else a new one.
  int revive_or_new(const std::vector<std::uint32_t>& cells) {
    std::size_t best_k = lost.size(), best_n = 0;
    for (std::size_t k = 0; k < lost.size(); ++k) {
      const std::vector<std::uint32_t>& lc = lost[k].cells;
      const std::size_t n = common_cells(cells, lc);
      if (2 * n >= std::min(cells.size(), lc.size()) && n > best_n) {
        best_k = k;
        best_n = n;
      }
    }
    if (best_k == lost.size()) {
      const int id = next_id++;
      if (birth_cells.size() <= static_cast<std::size_t>(id)) birth_cells.resize(id + 1);
      birth_cells[id] = cells;
      return id;
    }
    const int id = lost[best_k].id;
    lost.erase(lost.begin() + static_cast<std::ptrdiff_t>(best_k));
    // A merged id that parts again is no longer merged.
    merges.erase(std::remove_if(merges.begin(), merges.end(),
                                [&](const DeskMerge& m) { return m.from_id == id; }),
                 merges.end());
    return id;
  }

  // A region's claim on a previous desk id.
  struct Claim {
    int region;
    std::size_t overlap;  // cells of the region that held the id
    std::uint32_t first_cell;
  };
  // The claims of the accepted regions on the previous ids.
  struct Claims {
    // Heir of each previous id: the accepted region with the largest overlap (ties: the lower
    // first cell); settle_splits revisits the ids that several regions claim.
    std::vector<std::pair<int, Claim>> best;  // (old id, claim), few entries
    std::vector<int> split_ids;               // ids claimed by more than one region
    std::vector<std::pair<int, Claim>> all;   // every claim, in the order made
  };

  static void claim(Claims& claims, int id, const Claim& c) {
    for (auto& [bid, bc] : claims.best) {
      if (bid != id) continue;
      if (std::find(claims.split_ids.begin(), claims.split_ids.end(), id) ==
          claims.split_ids.end()) {
        claims.split_ids.push_back(id);
      }
      if (c.overlap > bc.overlap || (c.overlap == bc.overlap && c.first_cell < bc.first_cell)) {
        bc = c;
      }
      return;
    }
    claims.best.emplace_back(id, c);
  }

  // Per previous desk id in the region's cells, how many cells held it (in the order first met).
  [[nodiscard]] std::vector<std::pair<int, std::size_t>> previous_ids(const Region& reg) const {
    std::vector<std::pair<int, std::size_t>> counts;
    for (std::uint32_t i : reg.cells) {
      const int id = desk_layer[i];
      if (id == 0) continue;
      auto it =
          std::find_if(counts.begin(), counts.end(), [&](const auto& p) { return p.first == id; });
      if (it == counts.end()) {
        counts.emplace_back(id, 1);
      } else {
        ++it->second;
      }
    }
    return counts;
  }

  // The desk test of every examined region (into `accepted` and `is_desk`) and the claims of the
  // accepted ones on the previous ids in their cells.
  Claims evaluate_and_claim(const std::vector<int>& examined, std::vector<Desk>& accepted,
                            std::vector<char>& is_desk) {
    Claims claims;
    for (std::size_t e = 0; e < examined.size(); ++e) {
      const Region& reg = regions[examined[e]];
      is_desk[e] = evaluate(reg, accepted[e]);
      if (!is_desk[e]) continue;
      for (const auto& [id, n] : previous_ids(reg)) {
        claim(claims, id, {examined[e], n, reg.cells.front()});
        claims.all.emplace_back(id, Claim{examined[e], n, reg.cells.front()});
      }
    }
    return claims;
  }

  // When several regions claim an id (its region split), the heir is the one overlapping most
  // the cells where the id was first given, then the largest overlap, then the lower first cell.
  void settle_splits(Claims& claims) const {
    for (int id : claims.split_ids) {
      if (static_cast<std::size_t>(id) >= birth_cells.size() || birth_cells[id].empty()) continue;
      const std::vector<std::uint32_t>& birth = birth_cells[id];
      auto it = std::find_if(claims.best.begin(), claims.best.end(),
                             [&](const auto& b) { return b.first == id; });
      std::size_t best_birth = common_cells(regions[it->second.region].cells, birth);
      for (const auto& [cid, c] : claims.all) {
        if (cid != id || c.region == it->second.region) continue;
        const std::size_t n = common_cells(regions[c.region].cells, birth);
        const Claim& bc = it->second;
        if (n > best_birth ||
            (n == best_birth && (c.overlap > bc.overlap ||
                                 (c.overlap == bc.overlap && c.first_cell < bc.first_cell)))) {
          it->second = c;
          best_birth = n;
        }
      }
    }
  }

  // The previous ids that an accepted region keeps: for each region, the smallest of the ids
  // it inherits (the others merge into it).
  [[nodiscard]] static std::vector<int> kept_ids(const Claims& claims) {
    std::vector<int> kept;
    for (const auto& [id, c] : claims.best) {
      const bool smallest = std::none_of(
          claims.best.begin(), claims.best.end(),
          [&](const auto& other) { return other.second.region == c.region && other.first < id; });
      if (smallest) kept.push_back(id);
    }
    return kept;
  }

  // The other previous ids in play (gone, or merged into another) are lost: their cells, before
  // they are cleared. A desk's cells are contiguous in the lists: one lookup per run of an id.
  [[nodiscard]] std::vector<LostDesk> newly_lost_desks(const std::vector<int>& examined,
                                                       const DestroyedRegions& old,
                                                       const std::vector<int>& kept) const {
    std::vector<LostDesk> newly_lost;
    int run_id = 0;
    bool run_lost = false;
    auto note_lost = [&](std::uint32_t i) {
      const int id = desk_layer[i];
      if (id == 0) return;
      if (id != run_id) {
        run_id = id;
        run_lost = std::find(kept.begin(), kept.end(), id) == kept.end();
      }
      if (!run_lost) return;
      auto it = std::find_if(newly_lost.begin(), newly_lost.end(),
                             [&](const LostDesk& l) { return l.id == id; });
      if (it == newly_lost.end()) {
        newly_lost.push_back({id, {}});
        it = newly_lost.end() - 1;
      }
      it->cells.push_back(i);
    };
    for (const auto& [cells, id] : old) {
      if (id == 0) continue;
      for (std::uint32_t i : cells) note_lost(i);
    }
    for (int r : examined) {
      if (regions[r].desk_id == 0) continue;
      for (std::uint32_t i : regions[r].cells) note_lost(i);
    }
    return newly_lost;
  }

  // Clears the previous desk cells of everything examined or destroyed.
  void clear_desk_cells(const std::vector<int>& examined, const DestroyedRegions& old) {
    for (const auto& [cells, id] : old) {
      if (id == 0) continue;
      for (std::uint32_t i : cells) desk_layer[i] = 0;
    }
    for (int r : examined) {
      Region& reg = regions[r];
      if (reg.desk_id == 0) continue;
      for (std::uint32_t i : reg.cells) desk_layer[i] = 0;
      reg.desk_id = 0;
    }
  }

  // Ids of the accepted regions: inherited (smallest wins, others merged), or new in the order of
  // the first cell (revive_or_new).
  void assign_ids(const std::vector<int>& examined, const std::vector<char>& is_desk,
                  const Claims& claims) {
    std::vector<std::size_t> need_new;
    for (std::size_t e = 0; e < examined.size(); ++e) {
      Region& reg = regions[examined[e]];
      if (!is_desk[e]) continue;
      std::vector<int> inherited;
      for (const auto& [id, c] : claims.best) {
        if (c.region == examined[e]) inherited.push_back(id);
      }
      if (inherited.empty()) {
        need_new.push_back(e);
        continue;
      }
      std::sort(inherited.begin(), inherited.end());
      reg.desk_id = inherited.front();
      for (std::size_t k = 1; k < inherited.size(); ++k) {
        merges.push_back({inherited[k], inherited.front(), update_index});
      }
    }
    std::sort(need_new.begin(), need_new.end(), [&](std::size_t a, std::size_t b) {
      return regions[examined[a]].cells.front() < regions[examined[b]].cells.front();
    });
    for (std::size_t e : need_new) {
      regions[examined[e]].desk_id = revive_or_new(regions[examined[e]].cells);
    }
  }

  // A region that appears where a lost id was takes it back (a desk missed for some updates, or
  // two desks that the closing joined for some updates and that part again): the newly lost ids
  // join `lost` (ascending id), each with its cells ascending.
  void remember_lost(std::vector<LostDesk>& newly_lost) {
    if (newly_lost.empty()) return;
    for (LostDesk& l : newly_lost) {
      std::sort(l.cells.begin(), l.cells.end());
      lost.push_back(std::move(l));
    }
    std::sort(lost.begin(), lost.end(),
              [](const LostDesk& a, const LostDesk& b) { return a.id < b.id; });
  }

  // The accepted regions' desks (with their ids) and desk cells.
  void write_desks(const std::vector<int>& examined, const std::vector<Desk>& accepted) {
    for (std::size_t e = 0; e < examined.size(); ++e) {
      Region& reg = regions[examined[e]];
      if (reg.desk_id == 0) continue;
      reg.desk = accepted[e];
      reg.desk.id = reg.desk_id;
      for (std::uint32_t i : reg.cells) desk_layer[i] = static_cast<std::uint16_t>(reg.desk_id);
    }
  }

  // Assigns ids to the examined regions (tracking) and rewrites their desk cells. `old` holds
  // the cells and ids of the destroyed regions.
  void track(const std::vector<int>& examined, const DestroyedRegions& old) {
    std::vector<Desk> accepted(examined.size());
    std::vector<char> is_desk(examined.size(), 0);
    Claims claims = evaluate_and_claim(examined, accepted, is_desk);
    settle_splits(claims);
    const std::vector<int> kept = kept_ids(claims);
    std::vector<LostDesk> newly_lost = newly_lost_desks(examined, old, kept);
    clear_desk_cells(examined, old);
    assign_ids(examined, is_desk, claims);
    // Lost ids are remembered only now: an id lost in this update is not revived by it.
    remember_lost(newly_lost);
    write_desks(examined, accepted);
    std::sort(merges.begin(), merges.end(), [](const DeskMerge& a, const DeskMerge& b) {
      if (a.update != b.update) return a.update < b.update;
      if (a.into_id != b.into_id) return a.into_id < b.into_id;
      return a.from_id < b.from_id;
    });
  }

  void collect_desks() {
    desks.clear();
    for (const Region& reg : regions) {
      if (reg.alive && reg.desk_id != 0) desks.push_back(reg.desk);
    }
    std::sort(desks.begin(), desks.end(), [](const Desk& a, const Desk& b) { return a.id < b.id; });
  }

  void full(const mapping::HeightSlice& slice, const octomap::OcTree& tree) {
    // Keep the desk layer across the recomputation when the grid stays; move it along an
    // aligned, grown grid; clear it otherwise.
    std::vector<std::uint16_t> previous_layer;
    if (initialised && slice.grid() == grid) {
      previous_layer = std::move(desk_layer);
    } else if (initialised) {
      const Grid2& g = slice.grid();
      const double ox = (grid.origin_x - g.origin_x) / g.resolution;
      const double oy = (grid.origin_y - g.origin_y) / g.resolution;
      previous_layer.assign(g.size(), 0);
      if (g.resolution == grid.resolution && std::abs(ox - std::round(ox)) < 1e-6 &&
          std::abs(oy - std::round(oy)) < 1e-6) {
        const int dx = static_cast<int>(std::lround(ox)), dy = static_cast<int>(std::lround(oy));
        for (std::size_t i = 0; i < grid.size(); ++i) {
          if (desk_layer[i] == 0) continue;
          const Cell c = grid.cell_at(i);
          const Cell n{c.x + dx, c.y + dy};
          if (g.contains(n)) previous_layer[g.index(n)] = desk_layer[i];
        }
        // A shift keeps the row-major order of the cells.
        auto shift = [&](std::vector<std::uint32_t>& cells) {
          std::vector<std::uint32_t> moved;
          for (std::uint32_t i : cells) {
            const Cell c = grid.cell_at(i);
            const Cell n{c.x + dx, c.y + dy};
            if (g.contains(n)) moved.push_back(static_cast<std::uint32_t>(g.index(n)));
          }
          cells = std::move(moved);
        };
        for (LostDesk& l : lost) shift(l.cells);
        for (std::vector<std::uint32_t>& cells : birth_cells) shift(cells);
      } else {
        lost.clear();
        birth_cells.clear();
      }
    }
    DestroyedRegions old;
    setup(slice, tree);
    desk_layer = previous_layer.empty() ? std::vector<std::uint16_t>(grid.size(), 0)
                                        : std::move(previous_layer);
    count_from_tree(tree);
    const std::size_t n = grid.size();
    for (std::size_t i = 0; i < n; ++i) band_occupied[i] = slice.occupied(grid.cell_at(i)) ? 1 : 0;
    std::vector<std::uint32_t> changed;
    if (n > 0) close_window({0, 0, grid.width - 1, grid.height - 1}, changed);
    std::vector<int> examined;
    std::vector<std::uint32_t> stack;
    for (std::size_t i = 0; i < n; ++i) {
      if (mask[i] && label[i] < 0)
        examined.push_back(fill_region(static_cast<std::uint32_t>(i), stack));
    }
    // Every previous desk id is given up and claimed afresh: pass its cells as destroyed.
    DestroyedRegions all_old;
    {
      std::vector<std::uint32_t> cells;
      for (std::size_t i = 0; i < n; ++i) {
        if (desk_layer[i] != 0) cells.push_back(static_cast<std::uint32_t>(i));
      }
      all_old.emplace_back(std::move(cells), 1);  // any non-zero id: cleared by cell
    }
    track(examined, all_old);
    collect_desks();
    stats = {};
    stats.full = true;
    stats.dirty_cells = n;
    stats.cells_relabelled = n;
    stats.regions_examined = examined.size();
    ++update_index;
  }

  // Applies the voxel changes to the counts and takes the slice's changed band cells: the cells
  // whose counts or band state changed (each once, flagged in dirty_flag, which the caller
  // clears). `band_box` gets the box of the cells whose closing input changed.
  std::vector<std::uint32_t> apply_changes(const mapping::HeightSlice& slice,
                                           const std::vector<VoxelChange>& changes, Box& band_box) {
    std::vector<std::uint32_t> dirty;
    auto mark_dirty = [&](std::size_t i) {
      if (!dirty_flag[i]) {
        dirty_flag[i] = 1;
        dirty.push_back(static_cast<std::uint32_t>(i));
      }
    };
    std::vector<std::pair<std::uint32_t, std::uint8_t>> input_before;
    for (const VoxelChange& ch : changes) {
      const int kz = ch.key[2];
      const bool in_layers = kz >= kz_band_min && kz <= kz_top_max;
      const bool in_column = kz >= kz_col_min && kz <= kz_col_max;
      if (!in_layers && !in_column) continue;
      std::size_t i = 0;
      if (!cell_of_column(ch.key[0], ch.key[1], i)) continue;
      if (!dirty_flag[i]) input_before.emplace_back(static_cast<std::uint32_t>(i), input(i));
      mark_dirty(i);
      apply_voxel(i, kz, ch.before, ch.after);
    }
    for (const Cell& c : slice.last_changed_cells()) {
      const std::size_t i = grid.index(c);
      if (!dirty_flag[i]) input_before.emplace_back(static_cast<std::uint32_t>(i), input(i));
      mark_dirty(i);
    }
    for (std::uint32_t i : dirty) band_occupied[i] = slice.occupied(grid.cell_at(i)) ? 1 : 0;
    for (const auto& [i, before] : input_before) {
      if (input(i) != before) {
        const Cell c = grid.cell_at(i);
        band_box.x0 = std::min(band_box.x0, c.x);
        band_box.y0 = std::min(band_box.y0, c.y);
        band_box.x1 = std::max(band_box.x1, c.x);
        band_box.y1 = std::max(band_box.y1, c.y);
      }
    }
    return dirty;
  }

  // Regions touching a mask change are destroyed (into `old`) and filled afresh from their
  // cells and the changed cells' neighbourhoods; the new regions go to `examined`.
  void rebuild_regions(const std::vector<std::uint32_t>& mask_changed, DestroyedRegions& old,
                       std::vector<int>& examined) {
    std::vector<std::uint32_t> seeds;
    for (std::uint32_t i : mask_changed) {
      const Cell c = grid.cell_at(i);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell n{c.x + dx, c.y + dy};
          if (!grid.contains(n)) continue;
          const std::size_t j = grid.index(n);
          if (label[j] >= 0) {
            const std::size_t first = old.size();
            destroy_region(label[j], old);
            seeds.insert(seeds.end(), old[first].first.begin(), old[first].first.end());
          }
          seeds.push_back(static_cast<std::uint32_t>(j));
        }
      }
    }
    std::vector<std::uint32_t> stack;
    for (std::uint32_t s : seeds) {
      if (mask[s] && label[s] < 0) {
        const int r = fill_region(s, stack);
        stats.cells_relabelled += regions[r].cells.size();
        examined.push_back(r);
      }
    }
  }

  // Regions whose inputs changed within their cells or their ring are re-examined: the regions
  // of the dirty cells and their 8 neighbours join `examined` (each once).
  void add_regions_near(const std::vector<std::uint32_t>& dirty, std::vector<int>& examined) const {
    for (std::uint32_t i : dirty) {
      const Cell c = grid.cell_at(i);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell n{c.x + dx, c.y + dy};
          if (!grid.contains(n)) continue;
          const int r = label[grid.index(n)];
          if (r >= 0 && std::find(examined.begin(), examined.end(), r) == examined.end()) {
            examined.push_back(r);
          }
        }
      }
    }
  }

  void incremental(const mapping::HeightSlice& slice, const octomap::OcTree& tree,
                   const std::vector<VoxelChange>& changes) {
    (void)tree;
    stats = {};
    Box band_box{grid.width, grid.height, -1, -1};
    const std::vector<std::uint32_t> dirty = apply_changes(slice, changes, band_box);
    // Cells whose mask value changed.
    std::vector<std::uint32_t> mask_changed;
    if (!band_box.empty()) close_window(grow(band_box, 2 * radius_cells, grid), mask_changed);
    stats.dirty_cells = dirty.size();

    DestroyedRegions old;
    std::vector<int> examined;
    rebuild_regions(mask_changed, old, examined);
    add_regions_near(dirty, examined);
    for (std::uint32_t i : dirty) dirty_flag[i] = 0;
    std::sort(examined.begin(), examined.end(),
              [&](int a, int b) { return regions[a].cells.front() < regions[b].cells.front(); });
    track(examined, old);
    collect_desks();
    stats.regions_examined = examined.size();
    ++update_index;
  }
};

DeskTracker::DeskTracker(const DeskDetectorOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}
DeskTracker::~DeskTracker() = default;
DeskTracker::DeskTracker(DeskTracker&&) noexcept = default;
DeskTracker& DeskTracker::operator=(DeskTracker&&) noexcept = default;

const std::vector<Desk>& DeskTracker::update(const mapping::HeightSlice& slice,
                                             const octomap::OcTree& tree,
                                             const std::vector<mapping::VoxelChange>& changes) {
  Impl& m = *impl_;
  if (!m.initialised || !(slice.grid() == m.grid) || tree.getResolution() != m.voxel_res ||
      slice.band_key_min() != m.kz_band_min || slice.band_key_max() != m.kz_band_max) {
    m.full(slice, tree);
  } else {
    m.incremental(slice, tree, changes);
  }
  return m.desks;
}

const std::vector<Desk>& DeskTracker::recompute(const mapping::HeightSlice& slice,
                                                const octomap::OcTree& tree) {
  impl_->full(slice, tree);
  return impl_->desks;
}

const std::vector<Desk>& DeskTracker::desks() const { return impl_->desks; }
const std::vector<DeskMerge>& DeskTracker::merges() const { return impl_->merges; }
const DeskUpdateStats& DeskTracker::last_update() const { return impl_->stats; }
const DeskDetectorOptions& DeskTracker::options() const { return impl_->options; }
const std::vector<std::uint16_t>& DeskTracker::desk_id_layer() const { return impl_->desk_layer; }
const geometry::Grid2& DeskTracker::grid() const { return impl_->grid; }

void DeskTracker::write_to(mapping::LabelMap& label_map) const {
  label_map.clear_desk_ids();
  const Grid2& g = label_map.grid();
  for (const Desk& d : impl_->desks) {
    rasterize_polygon(g, d.polygon, [&](const Cell& c) {
      label_map.set_desk_id(c, static_cast<std::uint16_t>(d.id));
    });
  }
}

std::vector<Desk> detect_desks(const mapping::HeightSlice& slice, const octomap::OcTree& tree,
                               const DeskDetectorOptions& options) {
  DeskTracker tracker(options);
  return tracker.recompute(slice, tree);
}

}  // namespace coseek::perception
