// The fresh first-order Fast March over a map with one passable speed: an exact bucketed
// label-correcting march (docs/fmm.md).
//
// Queue: times fall into buckets of width h / kSubdivisions (h = one cell's travel time) on a
// ring; a bucket is a plain FIFO of cells and is processed in order, no heap. Processing a cell
// solves its four neighbours from their stencils and pushes every neighbour whose time drops,
// also one processed before (a later cell of the same bucket can lower it: re-opening). Every
// lowering is propagated, so the march ends at the fixed point of the upwind equations, i.e. the
// Fast Marching solution; it is not the "untidy" queue of Yatziv et al., whose error comes from
// freezing cells out of order. A new time is at most h above the time of the cell that produced
// it, so the ring needs only kSubdivisions + 2 buckets.
//
// Speed: the four neighbours' candidate times are computed together (two SSE2 pairs) without
// branches, and all four are stored as min(old, candidate) so the store addresses are known
// early (a neighbour's load of the same cell then waits for the data instead of being replayed).
// Blocked cells hold -inf: read through fabs they count as +inf, and min(-inf, x) never lowers
// them, so no state byte is read. A queue entry carries the low 32 bits of the time it was pushed
// with; an entry whose cell has been lowered since is skipped (processing it anyway would only
// repeat work, so a collision cannot change the result).

#include "fmm_uniform_march.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace coseek::geometry::detail {
namespace {

constexpr std::int64_t kSubdivisions = 16;
constexpr std::int64_t kRing = 64;  // a power of two > kSubdivisions + 2
static_assert((kRing & (kRing - 1)) == 0 && kRing > kSubdivisions + 2);

struct Entry {
  std::int32_t index;
  std::uint32_t tag;  // low 32 bits of the time pushed
};

inline std::uint32_t time_tag(double t) {
  std::uint64_t bits;
  std::memcpy(&bits, &t, sizeof bits);
  return static_cast<std::uint32_t>(bits);
}

#if !defined(__SSE2__)
// The same operations as the SSE2 path (minpd / maxpd semantics), so the same bits.
inline double vmin(double a, double b) { return a < b ? a : b; }
inline double vmax(double a, double b) { return a > b ? a : b; }
inline double solve1(double ax, double ay, double h, double two_h2) {
  const double a = vmin(ax, ay), b = vmax(ax, ay);
  const double d = b - a;
  const double disc = vmax(two_h2 - d * d, 0.0);
  const double two_sided = 0.5 * ((a + b) + std::sqrt(disc));
  return d < h ? two_sided : a + h;
}
#endif

}  // namespace

UniformMarchResult uniform_march(double* t, std::int32_t stride, double slowness_s,
                                 const std::vector<std::pair<std::int32_t, double>>& seeds,
                                 double max_time_s) {
  const double h = slowness_s;
  const double inv_w = static_cast<double>(kSubdivisions) / h;
  // The ring's buckets keep their capacity from one march to the next (per thread).
  thread_local std::array<std::vector<Entry>, kRing> ring;
  for (auto& bucket : ring) bucket.clear();
  std::size_t pending = 0;
  std::int64_t cur = std::numeric_limits<std::int64_t>::max();
  for (const auto& [i, ti] : seeds) {
    if (!(ti < t[i])) continue;
    t[i] = ti;
    cur = std::min(cur, static_cast<std::int64_t>(ti * inv_w));
  }
  for (const auto& [i, ti] : seeds) {
    if (t[i] != ti) continue;  // a duplicate with a larger time
    ring[static_cast<std::int64_t>(ti * inv_w) & (kRing - 1)].push_back({i, time_tag(ti)});
    ++pending;
  }
  UniformMarchResult r;
  const std::int32_t s = stride;
  const std::int32_t off[4] = {1, -1, s, -s};
#if defined(__SSE2__)
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const __m128d vh = _mm_set1_pd(h), vtwo_h2 = _mm_set1_pd(2.0 * h * h);
  const __m128d vhalf = _mm_set1_pd(0.5), vzero = _mm_setzero_pd();
  // |t[lo]|, |t[hi]| as a pair.
  auto load2 = [&](const double* lo, const double* hi) {
    return _mm_and_pd(_mm_loadh_pd(_mm_load_sd(lo), hi), abs_mask);
  };
  // Eq. 3.2 (two-sided) when the axes' upwind times differ by less than h, else eq. 3.3 / 3.4.
  auto solve2 = [&](__m128d ax, __m128d ay) {
    const __m128d a = _mm_min_pd(ax, ay), b = _mm_max_pd(ax, ay);
    const __m128d d = _mm_sub_pd(b, a);
    const __m128d disc = _mm_max_pd(_mm_sub_pd(vtwo_h2, _mm_mul_pd(d, d)), vzero);
    const __m128d two_sided = _mm_mul_pd(vhalf, _mm_add_pd(_mm_add_pd(a, b), _mm_sqrt_pd(disc)));
    const __m128d one_sided = _mm_add_pd(a, vh);
    const __m128d sel = _mm_cmplt_pd(d, vh);
    return _mm_or_pd(_mm_and_pd(sel, two_sided), _mm_andnot_pd(sel, one_sided));
  };
#else
  const double two_h2 = 2.0 * h * h;
#endif
  // The first bucket not processed: it starts more than one cell's time past max_time_s.
  const double stop_bucket = std::floor((max_time_s + h) * inv_w) + 1.0;
  for (; pending > 0; ++cur) {
    if (static_cast<double>(cur) >= stop_bucket) break;
    std::vector<Entry>& bucket = ring[cur & (kRing - 1)];
    for (std::size_t k = 0; k < bucket.size(); ++k) {  // grows while processed
      const Entry e = bucket[k];
      double* c = t + e.index;
      const double ti = *c;
      if (time_tag(ti) != e.tag) continue;  // lowered since: a newer entry exists
      ++r.processed;
      r.frozen_max_s = std::max(r.frozen_max_s, ti);
      // Neighbours c + 1, c - 1 (pair a) and c + s, c - s (pair b).
      alignas(16) double cand[4];
      unsigned lowered;
#if defined(__SSE2__)
      const __m128d vti = _mm_set1_pd(ti);
      const __m128d ax_a = _mm_min_pd(load2(c + 2, c - 2), vti);
      const __m128d ay_a = _mm_min_pd(load2(c + 1 + s, c - 1 + s), load2(c + 1 - s, c - 1 - s));
      const __m128d ax_b = _mm_min_pd(load2(c + s - 1, c - s - 1), load2(c + s + 1, c - s + 1));
      const __m128d ay_b = _mm_min_pd(load2(c + 2 * s, c - 2 * s), vti);
      const __m128d cand_a = solve2(ax_a, ay_a), cand_b = solve2(ax_b, ay_b);
      const __m128d old_a = _mm_loadh_pd(_mm_load_sd(c + 1), c - 1);
      const __m128d old_b = _mm_loadh_pd(_mm_load_sd(c + s), c - s);
      lowered = static_cast<unsigned>(_mm_movemask_pd(_mm_cmplt_pd(cand_a, old_a)) |
                                      (_mm_movemask_pd(_mm_cmplt_pd(cand_b, old_b)) << 2));
      const __m128d new_a = _mm_min_pd(old_a, cand_a), new_b = _mm_min_pd(old_b, cand_b);
      _mm_storel_pd(c + 1, new_a);
      _mm_storeh_pd(c - 1, new_a);
      _mm_storel_pd(c + s, new_b);
      _mm_storeh_pd(c - s, new_b);
      _mm_store_pd(cand, cand_a);
      _mm_store_pd(cand + 2, cand_b);
#else
      const double ax[4] = {vmin(std::fabs(c[2]), ti), vmin(std::fabs(c[-2]), ti),
                            vmin(std::fabs(c[s - 1]), std::fabs(c[s + 1])),
                            vmin(std::fabs(c[-s - 1]), std::fabs(c[-s + 1]))};
      const double ay[4] = {vmin(std::fabs(c[1 + s]), std::fabs(c[1 - s])),
                            vmin(std::fabs(c[-1 + s]), std::fabs(c[-1 - s])),
                            vmin(std::fabs(c[2 * s]), ti), vmin(std::fabs(c[-2 * s]), ti)};
      lowered = 0;
      for (int q = 0; q < 4; ++q) {
        cand[q] = solve1(ax[q], ay[q], h, two_h2);
        const double old = c[off[q]];
        if (cand[q] < old) lowered |= 1u << q;
        c[off[q]] = vmin(old, cand[q]);
      }
#endif
      while (lowered != 0) {
        const int q = __builtin_ctz(lowered);
        lowered &= lowered - 1;
        const std::int64_t b = std::max(cur, static_cast<std::int64_t>(cand[q] * inv_w));
        ring[b & (kRing - 1)].push_back({e.index + off[q], time_tag(cand[q])});
        ++pending;
      }
    }
    pending -= bucket.size();
    bucket.clear();
  }
  return r;
}

}  // namespace coseek::geometry::detail
