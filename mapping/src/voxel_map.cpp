#include "coseek/mapping/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "voxel_map_keys.hpp"

// The endpoint tests of a frame also have an AVX2 kernel, picked at run time (x86-64, GCC/Clang).
#if defined(__x86_64__) && defined(__GNUC__)
#define COSEEK_VOXEL_AVX2 1
#include <immintrin.h>
#else
#define COSEEK_VOXEL_AVX2 0
#endif

namespace coseek::mapping {

using detail::FlatKeySet;

namespace {

constexpr unsigned kTreeDepth = 16;

// One voxel update of a frame: Morton code << 1 | hit.
using Code = std::uint64_t;
[[nodiscard]] inline Code code_of(const octomap::OcTreeKey& k, bool hit) {
  return (detail::morton(k) << 1) | (hit ? 1u : 0u);
}

// A valid endpoint of the frame: the point itself, or where its ray is cut at max range.
struct Endpoint {
  octomap::point3d target;
  octomap::OcTreeKey key;
  bool truncated;
};

// Voxel flags of one frame over the key box the frame can touch, one bit per voxel and flag (so
// that the flags of a 3.5 m range, about 147^3 voxels, fit in a core's cache): `done` (flagged
// occupied by an endpoint, or free by a ray) and `truncated` (an endpoint cut at max range).
class FrameGrid {
 public:
  static constexpr std::size_t kMaxCells = std::size_t{48} << 20;

  // Covers keys [lo, hi]; false when that box is too large for a dense grid.
  bool reset(const int lo[3], const int hi[3]) {
    for (int i = 0; i < 3; ++i) {
      lo_[i] = lo[i];
      n_[i] = hi[i] - lo[i] + 1;
    }
    const std::size_t cells =
        static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1]) * n_[2];
    if (cells > kMaxCells) return false;
    const std::size_t words = (cells + 63) / 64;
    if (done_.size() < words) {
      done_.assign(words, 0);
      truncated_.assign(words, 0);
    }
    return true;
  }
  [[nodiscard]] bool contains(const octomap::OcTreeKey& k) const {
    for (int i = 0; i < 3; ++i) {
      const int d = static_cast<int>(k[i]) - lo_[i];
      if (d < 0 || d >= n_[i]) return false;
    }
    return true;
  }
  // Linear index of a key inside the box, and of per-axis offsets from its low corner.
  [[nodiscard]] std::size_t index_of(const octomap::OcTreeKey& k) const {
    const int d[3] = {k[0] - lo_[0], k[1] - lo_[1], k[2] - lo_[2]};
    return index_of(d);
  }
  [[nodiscard]] std::size_t index_of(const int d[3]) const {
    return static_cast<std::size_t>(d[0]) +
           static_cast<std::size_t>(n_[0]) *
               (static_cast<std::size_t>(d[1]) + static_cast<std::size_t>(n_[1]) * d[2]);
  }
  [[nodiscard]] int lo(int axis) const { return lo_[axis]; }
  [[nodiscard]] int n(int axis) const { return n_[axis]; }
  // The `done` bits (bit i & 63 of word i >> 6); a word set non-zero through them must be passed
  // to note_touched() for clear().
  [[nodiscard]] std::uint64_t* done_bits() { return done_.data(); }
  void note_touched(std::size_t word) { touched_.push_back(static_cast<std::uint32_t>(word)); }
  // Each flags the voxel at a linear index; true when it was not flagged so before. An endpoint
  // in range marks `done` before any ray is cast, so there it means occupied; a ray's mark_free
  // then flags free every voxel not flagged occupied or free already.
  bool mark_occupied(std::size_t i) { return set(done_, i); }
  bool mark_truncated(std::size_t i) { return set(truncated_, i); }
  bool mark_free(std::size_t i) { return set(done_, i); }
  void clear() {
    for (std::uint32_t w : touched_) done_[w] = truncated_[w] = 0;
    touched_.clear();
  }

 private:
  __attribute__((always_inline)) bool set(std::vector<std::uint64_t>& bits, std::size_t i) {
    std::uint64_t& w = bits[i >> 6];
    const std::uint64_t b = std::uint64_t{1} << (i & 63);
    if (w & b) return false;
    // Only a word that becomes non-zero is recorded for clear() (at most once per bit set).
    if (w == 0) touched_.push_back(static_cast<std::uint32_t>(i >> 6));
    w |= b;
    return true;
  }

  std::vector<std::uint64_t> done_, truncated_;
  std::vector<std::uint32_t> touched_;
  int lo_[3] = {0, 0, 0};
  int n_[3] = {0, 0, 0};
};

// The start of OcTree::computeRayKeys's DDA from `origin` (in voxel `key_origin`) towards `end`,
// in its arithmetic: the ray's length (float, as the unit direction), and per axis the step, the
// parameter of the first voxel border and the parameter between borders.
struct RayStart {
  float length = 0.0f;
  int step[3] = {0, 0, 0};
  double t_max[3] = {0.0, 0.0, 0.0};
  double t_delta[3] = {0.0, 0.0, 0.0};
};

__attribute__((always_inline)) inline RayStart ray_start(const octomap::OcTree& tree,
                                                         const octomap::point3d& origin,
                                                         const octomap::OcTreeKey& key_origin,
                                                         const octomap::point3d& end,
                                                         double resolution) {
  RayStart r;
  octomap::point3d direction = end - origin;
  r.length = static_cast<float>(direction.norm());
  direction /= r.length;
  for (unsigned i = 0; i < 3; ++i) {
    r.step[i] = direction(i) > 0.0 ? 1 : (direction(i) < 0.0 ? -1 : 0);
    if (r.step[i] != 0) {
      double border = tree.keyToCoord(key_origin[i]);
      border += static_cast<float>(r.step[i] * resolution * 0.5);
      r.t_max[i] = (border - origin(i)) / direction(i);
      r.t_delta[i] = resolution / std::fabs(direction(i));
    } else {
      r.t_max[i] = std::numeric_limits<double>::max();
      r.t_delta[i] = std::numeric_limits<double>::max();
    }
  }
  return r;
}

// The keys of OcTree::computeRayKeys(origin, end) (Amanatides & Woo DDA, same arithmetic, so the
// same keys): the origin's voxel up to, excluding, the end's voxel. `visit` gets each key.
template <class Visit>
void cast_ray(const octomap::OcTree& tree, const octomap::point3d& origin,
              const octomap::OcTreeKey& key_origin, const octomap::point3d& end,
              const octomap::OcTreeKey& key_end, Visit&& visit) {
  if (key_origin == key_end) return;
  visit(key_origin);
  const double resolution = tree.getResolution();
  RayStart r = ray_start(tree, origin, key_origin, end, resolution);
  const float length = r.length;
  int* const step = r.step;
  double* const t_max = r.t_max;
  double* const t_delta = r.t_delta;
  octomap::OcTreeKey current = key_origin;
  while (true) {
    unsigned dim;
    if (t_max[0] < t_max[1]) {
      dim = t_max[0] < t_max[2] ? 0 : 2;
    } else {
      dim = t_max[1] < t_max[2] ? 1 : 2;
    }
    current[dim] = static_cast<octomap::key_type>(current[dim] + step[dim]);
    t_max[dim] += t_delta[dim];
    if (current == key_end) return;
    // Past the end without meeting its voxel (rounding): stop, as computeRayKeys does.
    if (std::min(std::min(t_max[0], t_max[1]), t_max[2]) > length) return;
    visit(current);
  }
}

// The loop of cast_ray_dense for a ray that stays inside the grid's box (see there), with the
// set-up of cast_ray: each axis in its own scalars, the key tracked as offsets `d` from the box's
// low corner and as the linear index. Not inlined: the loop keeps its state in registers.
__attribute__((noinline)) void cast_inside(const double t_max[3], const double t_delta[3],
                                           const int step[3], float length, const int d[3],
                                           std::ptrdiff_t end_index, std::ptrdiff_t index,
                                           FrameGrid& grid,
                                           std::vector<octomap::OcTreeKey>& free_keys) {
  double t0 = t_max[0], t1 = t_max[1], t2 = t_max[2];
  const double dt0 = t_delta[0], dt1 = t_delta[1], dt2 = t_delta[2];
  const double len = length;
  int d0 = d[0], d1 = d[1], d2 = d[2];
  const int s0 = step[0], s1 = step[1], s2 = step[2];
  const std::ptrdiff_t is1 = s1 * static_cast<std::ptrdiff_t>(grid.n(0)),
                       is2 = s2 * static_cast<std::ptrdiff_t>(grid.n(0)) * grid.n(1);
  std::uint64_t* const bits = grid.done_bits();
  while (true) {
    if (t0 < t1) {
      if (t0 < t2) {
        t0 += dt0, d0 += s0, index += s0;
      } else {
        t2 += dt2, d2 += s2, index += is2;
      }
    } else if (t1 < t2) {
      t1 += dt1, d1 += s1, index += is1;
    } else {
      t2 += dt2, d2 += s2, index += is2;
    }
    if (index == end_index) return;
    if (std::min(std::min(t0, t1), t2) > len) return;
    std::uint64_t& w = bits[static_cast<std::size_t>(index) >> 6];
    const std::uint64_t b = std::uint64_t{1} << (static_cast<std::size_t>(index) & 63);
    if (w & b) continue;  // flagged occupied or free already
    if (w == 0) grid.note_touched(static_cast<std::size_t>(index) >> 6);
    w |= b;
    free_keys.emplace_back(static_cast<octomap::key_type>(d0 + grid.lo(0)),
                           static_cast<octomap::key_type>(d1 + grid.lo(1)),
                           static_cast<octomap::key_type>(d2 + grid.lo(2)));
  }
}

// cast_ray over a FrameGrid: the same keys in the same order, with the linear index stepped
// along (one bounds test per step, on the axis that moved). Keys not yet flagged occupied or free
// are flagged free and appended to `free_keys`; keys outside the box are skipped.
void cast_ray_dense(const octomap::OcTree& tree, const octomap::point3d& origin,
                    const octomap::OcTreeKey& key_origin, const octomap::point3d& end,
                    const octomap::OcTreeKey& key_end, FrameGrid& grid,
                    std::vector<octomap::OcTreeKey>& free_keys) {
  if (key_origin == key_end) return;
  int d[3];
  bool inside = true;
  for (int i = 0; i < 3; ++i) {
    d[i] = static_cast<int>(key_origin[i]) - grid.lo(i);
    inside = inside && d[i] >= 0 && d[i] < grid.n(i);
  }
  std::ptrdiff_t index = inside ? static_cast<std::ptrdiff_t>(grid.index_of(d)) : 0;
  auto visit = [&](const octomap::OcTreeKey& k) {
    if (grid.mark_free(static_cast<std::size_t>(index))) free_keys.push_back(k);
  };
  // Off the box (an origin outside it): fall back to full tests for this ray.
  if (!inside) {
    cast_ray(tree, origin, key_origin, end, key_end, [&](const octomap::OcTreeKey& k) {
      int e[3];
      for (int i = 0; i < 3; ++i) {
        e[i] = static_cast<int>(k[i]) - grid.lo(i);
        if (e[i] < 0 || e[i] >= grid.n(i)) return;
      }
      index = static_cast<std::ptrdiff_t>(grid.index_of(e));
      visit(k);
    });
    return;
  }
  visit(key_origin);
  const double resolution = tree.getResolution();
  RayStart r = ray_start(tree, origin, key_origin, end, resolution);
  const float length = r.length;
  int* const step = r.step;
  double* const t_max = r.t_max;
  double* const t_delta = r.t_delta;
  // A ray whose key box (the origin's and the end's keys, two keys of margin for rounding) lies
  // inside the grid's box stays inside it: every key it visits is entered at t <= length, so it
  // holds a point of the segment up to rounding. Its loop needs no bounds tests, and the end's
  // voxel is met exactly where the linear index reaches the end's (one index per key in the box).
  bool ray_inside = true;
  for (int i = 0; i < 3; ++i) {
    const int e = static_cast<int>(key_end[i]) - grid.lo(i);
    ray_inside = ray_inside && std::min(d[i], e) >= 2 && std::max(d[i], e) + 2 < grid.n(i);
  }
  if (ray_inside) {
    const int e[3] = {key_end[0] - grid.lo(0), key_end[1] - grid.lo(1), key_end[2] - grid.lo(2)};
    cast_inside(t_max, t_delta, step, length, d, static_cast<std::ptrdiff_t>(grid.index_of(e)),
                index, grid, free_keys);
    return;
  }
  // The loop of cast_ray with each axis in its own scalars (no per-step indexing by axis): keys
  // as ints (a ray between two keys of the map never wraps a 16-bit key), the same comparisons in
  // the same order, so the same keys.
  double t0 = t_max[0], t1 = t_max[1], t2 = t_max[2];
  const double dt0 = t_delta[0], dt1 = t_delta[1], dt2 = t_delta[2];
  const int s0 = step[0], s1 = step[1], s2 = step[2];
  int k0 = key_origin[0], k1 = key_origin[1], k2 = key_origin[2];
  const int e0 = key_end[0], e1 = key_end[1], e2 = key_end[2];
  int d0 = d[0], d1 = d[1], d2 = d[2];
  const unsigned n0 = static_cast<unsigned>(grid.n(0)), n1 = static_cast<unsigned>(grid.n(1)),
                 n2 = static_cast<unsigned>(grid.n(2));
  const std::ptrdiff_t is0 = s0, is1 = s1 * static_cast<std::ptrdiff_t>(grid.n(0)),
                       is2 = s2 * static_cast<std::ptrdiff_t>(grid.n(0)) * grid.n(1);
  const double len = length;
  int remaining = std::abs(e0 - k0) + std::abs(e1 - k1) + std::abs(e2 - k2);
  bool in_box = true;
  while (true) {
    bool axis_in;
    if (t0 < t1) {
      if (t0 < t2) {
        k0 += s0, t0 += dt0, d0 += s0, index += is0;
        axis_in = static_cast<unsigned>(d0) < n0;
      } else {
        k2 += s2, t2 += dt2, d2 += s2, index += is2;
        axis_in = static_cast<unsigned>(d2) < n2;
      }
    } else if (t1 < t2) {
      k1 += s1, t1 += dt1, d1 += s1, index += is1;
      axis_in = static_cast<unsigned>(d1) < n1;
    } else {
      k2 += s2, t2 += dt2, d2 += s2, index += is2;
      axis_in = static_cast<unsigned>(d2) < n2;
    }
    // Every step moves one axis towards (or past) the end's key, so the end's voxel can only be
    // met after exactly `remaining` steps (the keys' Manhattan distance).
    if (--remaining == 0 && k0 == e0 && k1 == e1 && k2 == e2) return;
    if (std::min(std::min(t0, t1), t2) > len) return;
    if (!in_box || !axis_in) {
      in_box = static_cast<unsigned>(d0) < n0 && static_cast<unsigned>(d1) < n1 &&
               static_cast<unsigned>(d2) < n2;
      if (!in_box) continue;
    }
    if (!grid.mark_free(static_cast<std::size_t>(index))) continue;
    free_keys.emplace_back(static_cast<octomap::key_type>(k0), static_cast<octomap::key_type>(k1),
                           static_cast<octomap::key_type>(k2));
  }
}

#if COSEEK_VOXEL_AVX2
// The tests of the endpoint pass for points [0, 4 * (n / 4)), four at a time, with the float and
// double arithmetic of the scalar pass (octomath's float norm, checked against the range in
// double; OcTree::coordToKeyChecked's floor(resolution_factor * coordinate) + 32768): per point a
// PointClass and, for kInRange, its packed key (detail::pack).
enum PointClass : std::uint8_t { kInRange = 0, kNonFinite = 1, kBeyondRange = 2, kOffMap = 3 };
__attribute__((target("avx2"))) std::size_t classify_points_avx2(
    const Eigen::Vector3f* points, std::size_t n, const octomap::point3d& origin, double max_range,
    double resolution_factor, std::uint8_t* classes, std::uint64_t* keys) {
  const std::size_t blocks = n / 4;
  const __m128 ox = _mm_set1_ps(origin.x()), oy = _mm_set1_ps(origin.y()),
               oz = _mm_set1_ps(origin.z());
  const __m128 zero = _mm_setzero_ps();
  const __m256d range = _mm256_set1_pd(max_range), factor = _mm256_set1_pd(resolution_factor);
  const __m128i half = _mm_set1_epi32(32768), limit = _mm_set1_epi32(65536),
                minus_one = _mm_set1_epi32(-1);
  alignas(16) std::int32_t k[3][4];
  for (std::size_t b = 0; b < blocks; ++b) {
    const Eigen::Vector3f* p = points + 4 * b;
    const __m128 x = _mm_setr_ps(p[0].x(), p[1].x(), p[2].x(), p[3].x());
    const __m128 y = _mm_setr_ps(p[0].y(), p[1].y(), p[2].y(), p[3].y());
    const __m128 z = _mm_setr_ps(p[0].z(), p[1].z(), p[2].z(), p[3].z());
    // Finite: v - v is 0 (NaN for inf and NaN).
    const __m128 finite = _mm_and_ps(_mm_and_ps(_mm_cmp_ps(_mm_sub_ps(x, x), zero, _CMP_EQ_OQ),
                                                _mm_cmp_ps(_mm_sub_ps(y, y), zero, _CMP_EQ_OQ)),
                                     _mm_cmp_ps(_mm_sub_ps(z, z), zero, _CMP_EQ_OQ));
    const __m128 dx = _mm_sub_ps(x, ox), dy = _mm_sub_ps(y, oy), dz = _mm_sub_ps(z, oz);
    const __m128 n2 =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
    const __m256d in_range = _mm256_cmp_pd(_mm256_sqrt_pd(_mm256_cvtps_pd(n2)), range, _CMP_LE_OQ);
    __m128i on_map = minus_one;
    const __m128 axes[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
      const __m256d scaled = _mm256_mul_pd(_mm256_cvtps_pd(axes[a]), factor);
      const __m128i key = _mm_add_epi32(_mm256_cvttpd_epi32(_mm256_floor_pd(scaled)), half);
      on_map = _mm_and_si128(
          on_map, _mm_and_si128(_mm_cmpgt_epi32(key, minus_one), _mm_cmplt_epi32(key, limit)));
      _mm_store_si128(reinterpret_cast<__m128i*>(k[a]), key);
    }
    const int f = _mm_movemask_ps(finite);
    const int r = _mm256_movemask_pd(in_range);
    const int m = _mm_movemask_ps(_mm_castsi128_ps(on_map));
    for (int l = 0; l < 4; ++l) {
      const std::size_t i = 4 * b + static_cast<std::size_t>(l);
      const int bit = 1 << l;
      classes[i] = !(f & bit)   ? kNonFinite
                   : !(r & bit) ? kBeyondRange
                   : !(m & bit) ? kOffMap
                                : kInRange;
      keys[i] = static_cast<std::uint64_t>(k[0][l] & 0xFFFF) |
                (static_cast<std::uint64_t>(k[1][l] & 0xFFFF) << 16) |
                (static_cast<std::uint64_t>(k[2][l] & 0xFFFF) << 32);
    }
  }
  return 4 * blocks;
}
#endif

// Sorts codes by their value (LSD radix sort over the bits in which they differ).
void radix_sort(std::vector<Code>& codes, std::vector<Code>& buffer) {
  if (codes.size() < 2) return;
  Code diff = 0;
  for (Code c : codes) diff |= c ^ codes[0];
  int bits = 0;
  while (bits < 64 && (diff >> bits) != 0) ++bits;
  constexpr int kDigit = 11;
  std::vector<std::uint32_t> count(std::size_t{1} << kDigit);
  buffer.resize(codes.size());
  for (int shift = 0; shift < bits; shift += kDigit) {
    std::fill(count.begin(), count.end(), 0);
    for (Code c : codes) ++count[(c >> shift) & ((1u << kDigit) - 1)];
    std::uint32_t sum = 0;
    for (auto& n : count) {
      const std::uint32_t here = n;
      n = sum;
      sum += here;
    }
    for (Code c : codes) buffer[count[(c >> shift) & ((1u << kDigit) - 1)]++] = c;
    codes.swap(buffer);
  }
}

// What VoxelMap::integrate's stages share about a frame: the tree, the sensor (its voxel, when it
// is on the map) and the options that decide the updates.
struct FrameContext {
  const octomap::OcTree& tree;
  octomap::point3d origin;
  octomap::OcTreeKey key_origin;
  bool origin_ok;
  double max_range;  // < 0: unlimited
  bool per_point;    // RayCasting::kPerPoint: a ray to every point, not one per endpoint voxel
};

// Where a frame's voxels are flagged: in the dense FrameGrid over the key box [lo, hi] (`dense`),
// else in the hash sets. With a range limit the box is known up front and the points are marked
// as they are tested (`single_pass`); otherwise lo / hi gather the endpoints' keys first.
struct FramePlan {
  bool dense = false;
  bool single_pass = false;
  int lo[3], hi[3];
};

}  // namespace

struct VoxelMap::Scratch {
  std::vector<Endpoint> endpoints;
  FrameGrid grid;
  FlatKeySet occupied;  // used instead of the grid when the frame's key box is too large
  FlatKeySet free;
  FlatKeySet truncated;
  std::vector<octomap::OcTreeKey> occupied_keys;
  std::vector<octomap::OcTreeKey> free_keys;
  std::vector<Endpoint> rays;         // the endpoints to cast a ray to
  std::vector<std::uint8_t> classes;  // per point, of the vectorised endpoint tests
  std::vector<std::uint64_t> keys;
  std::vector<Code> codes;
  std::vector<Code> buffer;

  // VoxelMap::integrate's stages, in order (always inlined into it).
  FramePlan plan_frame(const FrameContext& frame);
  void collect_endpoints(const FrameContext& frame, const std::vector<Eigen::Vector3f>& points,
                         FramePlan& plan, IntegrationStats& stats);
  void cast_free_rays(const FrameContext& frame, bool dense, IntegrationStats& stats);
  void sort_updates(IntegrationStats& stats);
  // Parts of collect_endpoints.
  void add_point(const FrameContext& frame, const Eigen::Vector3f& q, FramePlan& plan,
                 IntegrationStats& stats);
  void mark(const FrameContext& frame, const FramePlan& plan, const Endpoint& e);
#if COSEEK_VOXEL_AVX2
  std::size_t add_points_avx2(const FrameContext& frame, const std::vector<Eigen::Vector3f>& points,
                              FramePlan& plan, IntegrationStats& stats);
#endif
};

// The frame's key box when the range is limited (the origin's voxel +- the range, plus spare
// keys for rays that overshoot by rounding) and whether dense flags can cover it.
__attribute__((always_inline)) inline FramePlan VoxelMap::Scratch::plan_frame(
    const FrameContext& frame) {
  FramePlan plan;
  if (frame.origin_ok && frame.max_range >= 0.0) {
    const int reach = static_cast<int>(std::ceil(frame.max_range / frame.tree.getResolution())) + 3;
    for (int i = 0; i < 3; ++i) {
      plan.lo[i] = frame.key_origin[i] - reach;
      plan.hi[i] = frame.key_origin[i] + reach;
    }
    plan.single_pass = plan.dense = grid.reset(plan.lo, plan.hi);
  }
  return plan;
}

// Flags an endpoint's voxel (occupied, or truncated when cut at max range); the first endpoint in
// a voxel (every one with per-point casting) gets a ray.
__attribute__((always_inline)) inline void VoxelMap::Scratch::mark(const FrameContext& frame,
                                                                   const FramePlan& plan,
                                                                   const Endpoint& e) {
  bool first;
  if (plan.dense) {
    const std::size_t i = grid.index_of(e.key);
    first = e.truncated ? grid.mark_truncated(i) : grid.mark_occupied(i);
  } else {
    first = (e.truncated ? truncated : occupied).insert(detail::pack(e.key));
  }
  if (first && !e.truncated) occupied_keys.push_back(e.key);
  if (first || frame.per_point) rays.push_back(e);
}

// One point's endpoint, with the same tests and float arithmetic as OcTree::computeUpdate:
// dropped when not finite or off the map (or off the box in one pass), cut at max range.
void VoxelMap::Scratch::add_point(const FrameContext& frame, const Eigen::Vector3f& q,
                                  FramePlan& plan, IntegrationStats& stats) {
  if (!q.allFinite()) {
    ++stats.dropped_nonfinite;
    return;
  }
  const octomap::point3d& origin = frame.origin;
  const double max_range = frame.max_range;
  const octomap::point3d p(q.x(), q.y(), q.z());
  Endpoint e{p, {}, false};
  if (!(max_range < 0.0 || (p - origin).norm() <= max_range)) {
    ++stats.beyond_max_range;
    e.target = origin + (p - origin).normalized() * static_cast<float>(max_range);
    e.truncated = true;
  }
  octomap::OcTreeKey key;
  if (!frame.tree.coordToKeyChecked(e.target, key) || (plan.single_pass && !grid.contains(key))) {
    ++stats.dropped_outside_map;
    return;
  }
  e.key = key;
  if (plan.single_pass) {
    mark(frame, plan, e);
    return;
  }
  for (int i = 0; i < 3; ++i) {
    plan.lo[i] = std::min(plan.lo[i], static_cast<int>(key[i]));
    plan.hi[i] = std::max(plan.hi[i], static_cast<int>(key[i]));
  }
  endpoints.push_back(e);
}

#if COSEEK_VOXEL_AVX2
// add_point's tests four points at a time (one pass only), for the points up to the last multiple
// of four; those beyond the range still take add_point. Returns how many points it took.
__attribute__((always_inline)) inline std::size_t VoxelMap::Scratch::add_points_avx2(
    const FrameContext& frame, const std::vector<Eigen::Vector3f>& points, FramePlan& plan,
    IntegrationStats& stats) {
  const std::size_t n = points.size();
  classes.resize(n);
  keys.resize(n);
  const std::size_t done =
      classify_points_avx2(points.data(), n, frame.origin, frame.max_range,
                           1.0 / frame.tree.getResolution(), classes.data(), keys.data());
  for (std::size_t i = 0; i < done; ++i) {
    const Eigen::Vector3f& q = points[i];
    switch (classes[i]) {
      case kNonFinite:
        ++stats.dropped_nonfinite;
        continue;
      case kOffMap:
        ++stats.dropped_outside_map;
        continue;
      case kBeyondRange:
        add_point(frame, q, plan, stats);
        continue;
      default:
        break;
    }
    const octomap::OcTreeKey k = detail::unpack(keys[i]);
    if (!grid.contains(k)) {
      ++stats.dropped_outside_map;
      continue;
    }
    mark(frame, plan, Endpoint{octomap::point3d(q.x(), q.y(), q.z()), k, false});
  }
  return done;
}
#endif

// Every point's endpoint tested and its voxel flagged (occupied wins over truncated). In two
// passes (no range limit) the endpoints are collected first, then flagged over the box of their
// keys (two keys of margin), densely when that box is small enough.
__attribute__((always_inline)) inline void VoxelMap::Scratch::collect_endpoints(
    const FrameContext& frame, const std::vector<Eigen::Vector3f>& points, FramePlan& plan,
    IntegrationStats& stats) {
  for (int i = 0; i < 3; ++i) plan.lo[i] = plan.hi[i] = frame.origin_ok ? frame.key_origin[i] : 0;
  std::size_t first_scalar = 0;
#if COSEEK_VOXEL_AVX2
  static const bool kAvx2 = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  if (plan.single_pass && kAvx2) first_scalar = add_points_avx2(frame, points, plan, stats);
#endif
  for (std::size_t i = first_scalar; i < points.size(); ++i)
    add_point(frame, points[i], plan, stats);
  if (!plan.single_pass) {
    for (int i = 0; i < 3; ++i) {
      plan.lo[i] -= 2;
      plan.hi[i] += 2;
    }
    plan.dense = !endpoints.empty() && grid.reset(plan.lo, plan.hi);
    if (!plan.dense) {
      occupied.clear();
      free.clear();
      truncated.clear();
    }
    for (const Endpoint& e : endpoints) mark(frame, plan, e);
  }
}

// Free space: one discrete ray per distinct endpoint voxel (or per point). Occupied wins.
__attribute__((always_inline)) inline void VoxelMap::Scratch::cast_free_rays(
    const FrameContext& frame, bool dense, IntegrationStats& stats) {
  stats.rays_cast = rays.size();
  if (dense) {
    for (const Endpoint& e : rays)
      cast_ray_dense(frame.tree, frame.origin, frame.key_origin, e.target, e.key, grid, free_keys);
  } else {
    for (const Endpoint& e : rays) {
      cast_ray(frame.tree, frame.origin, frame.key_origin, e.target, e.key,
               [&](const octomap::OcTreeKey& k) {
                 const std::uint64_t packed = detail::pack(k);
                 if (!occupied.contains(packed) && free.insert(packed)) free_keys.push_back(k);
               });
    }
  }
}

// The frame's updates as codes (free first, then occupied), sorted in Morton order.
__attribute__((always_inline)) inline void VoxelMap::Scratch::sort_updates(
    IntegrationStats& stats) {
  stats.free_updates = free_keys.size();
  stats.occupied_updates = occupied_keys.size();
  codes.reserve(free_keys.size() + occupied_keys.size());
  for (const auto& k : free_keys) codes.push_back(code_of(k, false));
  for (const auto& k : occupied_keys) codes.push_back(code_of(k, true));
  if (codes.empty()) return;
  radix_sort(codes, buffer);
}

namespace {

// Applies sorted, distinct-key updates below `node` (at `depth`, root 0) exactly as a sequence of
// OcTree::updateNode(key, hit, lazy_eval = false) calls would leave the leaves: one log-odds
// addition with clamping per key, expansion of pruned nodes, inner nodes set to the maximum of
// their children, collapsible nodes pruned. Records state changes.
class BatchUpdater {
 public:
  BatchUpdater(octomap::OcTree& tree, std::vector<VoxelChange>& changes)
      : tree_(tree),
        changes_(changes),
        hit_(tree.getProbHitLog()),
        miss_(tree.getProbMissLog()),
        min_(tree.getClampingThresMinLog()),
        max_(tree.getClampingThresMaxLog()) {}

  // Applies the sorted updates [begin, end) below `node`; true when some leaf value changed (as
  // updateNode(), which returns before touching the path when the leaf is already clamped: inner
  // nodes above unchanged leaves keep their value and pruning, so they are not recomputed).
  bool apply(octomap::OcTreeNode* node, bool just_created, unsigned depth, const Code* begin,
             const Code* end) {
    if (depth == kTreeDepth) return apply_leaf(node, just_created, *begin);
    if (!just_created && !tree_.nodeHasChildren(node)) {
      // A pruned leaf covering all these keys: updateNode() returns early for keys already
      // clamped in the update's direction; expand only if some key changes.
      const float v = node->getLogOdds();
      const bool any_change =
          std::any_of(begin, end, [&](Code c) { return (c & 1) ? v < max_ : v > min_; });
      if (!any_change) return false;
      tree_.expandNode(node);
    }
    const unsigned shift = 1 + 3 * (kTreeDepth - 1 - depth);
    bool changed = false;
    const Code* it = begin;
    while (it != end) {
      const unsigned pos = static_cast<unsigned>((*it >> shift) & 7);
      const Code* group_end = it + 1;
      while (group_end != end && ((*group_end >> shift) & 7) == pos) ++group_end;
      bool created = false;
      if (!tree_.nodeChildExists(node, pos)) {
        tree_.createNodeChild(node, pos);
        created = true;
      }
      changed = apply(tree_.getNodeChild(node, pos), created, depth + 1, it, group_end) || changed;
      it = group_end;
    }
    if (changed && !tree_.pruneNode(node)) node->updateOccupancyChildren();
    return changed;
  }

 private:
  // True when the leaf's value changed.
  bool apply_leaf(octomap::OcTreeNode* leaf, bool just_created, Code c) {
    const bool hit = (c & 1) != 0;
    const VoxelState before = just_created ? VoxelState::kUnknown : classify(tree_, leaf);
    if (!just_created) {
      const float v = leaf->getLogOdds();
      if (hit ? v >= max_ : v <= min_) return false;  // updateNode's early abort
    }
    tree_.updateNodeLogOdds(leaf, hit ? hit_ : miss_);
    const VoxelState after = classify(tree_, leaf);
    if (after != before) changes_.push_back({detail::unmorton(c >> 1), before, after});
    return true;
  }

  octomap::OcTree& tree_;
  std::vector<VoxelChange>& changes_;
  float hit_, miss_, min_, max_;
};

}  // namespace

VoxelMap::VoxelMap(const VoxelMapOptions& options)
    : options_(options),
      tree_(std::make_unique<octomap::OcTree>(options.resolution_m)),
      scratch_(std::make_unique<Scratch>()) {
  if (!(options.resolution_m > 0.0)) throw Error("voxel map: resolution_m must be positive");
  apply_sensor_model();
}

VoxelMap::VoxelMap(std::unique_ptr<octomap::OcTree> tree, const VoxelMapOptions& options)
    : options_(options), tree_(std::move(tree)), scratch_(std::make_unique<Scratch>()) {
  options_.resolution_m = tree_->getResolution();
  apply_sensor_model();
}

VoxelMap::~VoxelMap() = default;
VoxelMap::VoxelMap(VoxelMap&&) noexcept = default;
VoxelMap& VoxelMap::operator=(VoxelMap&&) noexcept = default;

void VoxelMap::apply_sensor_model() {
  tree_->setProbHit(options_.prob_hit);
  tree_->setProbMiss(options_.prob_miss);
  tree_->setClampingThresMin(options_.clamping_min);
  tree_->setClampingThresMax(options_.clamping_max);
  tree_->setOccupancyThres(options_.occupancy_threshold);
}

// A frame in stages: the frame's key box, the endpoints tested and flagged, the free rays cast,
// the updates sorted and applied in one batch (see docs/mapping_voxel.md).
IntegrationStats VoxelMap::integrate(const std::vector<Eigen::Vector3f>& points_world,
                                     const Eigen::Vector3d& sensor_origin_world) {
  IntegrationStats stats;
  stats.points_in = points_world.size();
  changes_.clear();
  Scratch& s = *scratch_;
  s.endpoints.clear();
  s.occupied_keys.clear();
  s.free_keys.clear();
  s.rays.clear();
  s.codes.clear();

  FrameContext frame{*tree_,
                     octomap::point3d(static_cast<float>(sensor_origin_world.x()),
                                      static_cast<float>(sensor_origin_world.y()),
                                      static_cast<float>(sensor_origin_world.z())),
                     {},
                     false,
                     options_.max_range_m,
                     options_.ray_casting == RayCasting::kPerPoint};
  frame.origin_ok = tree_->coordToKeyChecked(frame.origin, frame.key_origin);
  FramePlan plan = s.plan_frame(frame);
  s.collect_endpoints(frame, points_world, plan, stats);
  if (frame.origin_ok) s.cast_free_rays(frame, plan.dense, stats);
  if (plan.dense) s.grid.clear();
  s.sort_updates(stats);
  if (s.codes.empty()) return stats;

  const Code* begin = s.codes.data();
  const Code* end = begin + s.codes.size();
  if (tree_->getRoot() == nullptr) {
    // The root can only be created by updateNode(): let it apply the first update.
    const octomap::OcTreeKey first = detail::unmorton(*begin >> 1);
    tree_->updateNode(first, (*begin & 1) != 0, false);
    changes_.push_back({first, VoxelState::kUnknown, state(first)});
    ++begin;
  }
  if (begin != end) BatchUpdater(*tree_, changes_).apply(tree_->getRoot(), false, 0, begin, end);
  stats.state_changes = changes_.size();
  return stats;
}

void VoxelMap::clear() {
  tree_->clear();
  changes_.clear();
}

VoxelState VoxelMap::state(const octomap::OcTreeKey& key) const {
  return classify(*tree_, tree_->search(key));
}

VoxelState VoxelMap::state_at(const Eigen::Vector3d& point_world) const {
  octomap::OcTreeKey key;
  if (!tree_->coordToKeyChecked(point_world.x(), point_world.y(), point_world.z(), key)) {
    return VoxelState::kUnknown;
  }
  return state(key);
}

// ---------------------------------------------------------------------------------------------
// Files

namespace {

enum class FileKind { kBinary, kFull };

FileKind kind_of(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".bt") return FileKind::kBinary;
  if (ext == ".ot") return FileKind::kFull;
  throw Error::in_file(path.string(),
                       "unknown voxel map extension '" + ext + "' (expected .bt or .ot)");
}

// Walks the node stream of a .bt (2 bytes per inner node) or .ot (4-byte value + child mask per
// node) file without building anything, so that a truncated or corrupt file is reported instead
// of being handed to OctoMap's reader, which does not check for the end of its input.
class NodeStreamCheck {
 public:
  NodeStreamCheck(const std::string& bytes, std::size_t pos, FileKind kind)
      : bytes_(bytes), pos_(pos), kind_(kind) {}

  // Returns the number of nodes, or an error message.
  bool run(std::size_t& nodes, std::string& problem) {
    nodes_ = 1;
    if (!node(0, problem)) return false;
    nodes = nodes_;
    return true;
  }
  [[nodiscard]] std::size_t end() const { return pos_; }

 private:
  bool node(unsigned depth, std::string& problem) {
    if (kind_ == FileKind::kBinary) {
      if (pos_ + 2 > bytes_.size()) return truncated(problem);
      const auto b0 = static_cast<unsigned char>(bytes_[pos_]);
      const auto b1 = static_cast<unsigned char>(bytes_[pos_ + 1]);
      pos_ += 2;
      const unsigned bits = b0 | (b1 << 8);
      for (unsigned i = 0; i < 8; ++i) {
        const unsigned c = (bits >> (2 * i)) & 3;
        if (c != 0) ++nodes_;
        if (c != 3) continue;
        if (depth + 1 >= kTreeDepth) return deep(problem);
        if (!node(depth + 1, problem)) return false;
      }
      return true;
    }
    if (pos_ + 5 > bytes_.size()) return truncated(problem);
    const auto mask = static_cast<unsigned char>(bytes_[pos_ + 4]);
    pos_ += 5;
    for (unsigned i = 0; i < 8; ++i) {
      if (!(mask & (1u << i))) continue;
      ++nodes_;
      if (depth + 1 > kTreeDepth) return deep(problem);
      if (!node(depth + 1, problem)) return false;
    }
    return true;
  }
  bool truncated(std::string& problem) {
    problem = "truncated octree data (ends inside node " + std::to_string(nodes_) + ", byte " +
              std::to_string(bytes_.size()) + ")";
    return false;
  }
  static bool deep(std::string& problem) {
    problem = "corrupt octree data (nodes nested deeper than 16 levels)";
    return false;
  }

  const std::string& bytes_;
  std::size_t pos_;
  FileKind kind_;
  std::size_t nodes_ = 0;
};

}  // namespace

void VoxelMap::save(const std::filesystem::path& path) const {
  const FileKind kind = kind_of(path);
  write_file_atomically(
      path,
      [&](std::ostream& out) {
        const bool ok =
            kind == FileKind::kBinary ? tree_->writeBinaryConst(out) : tree_->write(out);
        if (!ok || !out) throw Error::in_file(path.string(), "cannot write the voxel map");
      },
      /*binary=*/true);
}

VoxelMap VoxelMap::load(const std::filesystem::path& path, const VoxelMapOptions& options) {
  const std::string name = path.string();
  const FileKind kind = kind_of(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::in_file(name, "cannot open the voxel map");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  // Header: a magic first line, then "#" comments and "id", "size", "res" lines up to "data".
  const std::string magic =
      kind == FileKind::kBinary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string& line) {
    if (pos >= bytes.size()) return false;
    std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string::npos) nl = bytes.size();
    line = bytes.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = std::min(bytes.size(), nl + 1);
    ++line_no;
    return true;
  };
  std::string line;
  if (!next_line(line) || line.rfind(magic, 0) != 0) {
    throw Error::at_line(name, 1,
                         "not an OctoMap " +
                             std::string(kind == FileKind::kBinary ? ".bt" : ".ot") +
                             " file (expected '" + magic + "')");
  }
  std::string id;
  long long size = -1;
  double res = 0.0;
  bool data = false;
  while (next_line(line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string token;
    words >> token;
    if (token == "data") {
      data = true;
      break;
    }
    if (token == "id") {
      words >> id;
    } else if (token == "size") {
      words >> size;
    } else if (token == "res") {
      words >> res;
    } else {
      throw Error::at_line(name, line_no, "unexpected header line '" + line + "'");
    }
    if (words.fail()) throw Error::at_line(name, line_no, "bad header line '" + line + "'");
  }
  if (!data) throw Error::in_file(name, "truncated header (no 'data' line)");
  if (id != "OcTree") {
    throw Error::in_file(name, "octree type '" + id + "' is not supported (expected OcTree)");
  }
  if (!(res > 0.0)) throw Error::in_file(name, "missing or invalid resolution ('res')");

  const std::size_t data_begin = pos;
  std::size_t nodes = 0;
  if (data_begin < bytes.size() || size != 0) {
    NodeStreamCheck check(bytes, data_begin, kind);
    std::string problem;
    if (!check.run(nodes, problem)) throw Error::in_file(name, problem);
    if (size >= 0 && static_cast<long long>(nodes) != size) {
      throw Error::in_file(name, "octree data holds " + std::to_string(nodes) +
                                     " nodes, the header says " + std::to_string(size));
    }
  }

  auto tree = std::make_unique<octomap::OcTree>(res);
  std::istringstream stream(bytes);
  if (kind == FileKind::kBinary) {
    if (!tree->readBinary(stream)) throw Error::in_file(name, "OctoMap could not read the file");
  } else {
    stream.seekg(static_cast<std::streamoff>(data_begin));
    if (nodes > 0) tree->readData(stream);
    if (!stream || tree->size() != nodes) {
      throw Error::in_file(name, "OctoMap could not read the octree data");
    }
  }
  return VoxelMap(std::move(tree), options);
}

}  // namespace coseek::mapping
