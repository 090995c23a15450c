// The Fast Marching Method (thesis 3.2) with incremental resume. Layout: flat padded arrays
// (kPad blocked cells around the grid, so neighbour offsets need no bounds checks), one byte of
// state and one of speed class per cell, a binary min-heap of (time, cell) with lazy deletion.
// t_ holds frozen and tentative (band) times; the upwind solve reads both: a tentative time is
// an upper bound of the final one and the solve is monotone, so the cell is solved again, and
// only lowered, when that neighbour freezes.
//
// Incremental update (docs/fmm.md): cells that became slower invalidate every cell reachable
// from them along strictly increasing old times (a superset of their upwind dependents); those
// are reset to Unknown and re-marched from the still-valid region. Cells that became faster are
// re-solved and, with every cell whose re-solve would lower its frozen time, re-opened into the
// band; the march then runs with re-opening enabled until it is a fixed point of the upwind
// equations, which is unique and therefore equal to a fresh solve.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "coseek/core/error.hpp"
#include "coseek/geometry/grid_ray.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "fmm_uniform_march.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace coseek::geometry {
namespace {
constexpr double kInf = kInfiniteTime;
// Relative margin below which a re-solve is not a lowering (floating-point noise).
constexpr double kReopenTolerance = 1e-12;

// One Pool per thread, made on first use, and whether this thread's one is already destroyed
// (fields destroyed after it, at thread exit, free their storage themselves).
template <class Pool>
class PerThread {
 public:
  PerThread() = default;
  PerThread(const PerThread&) = delete;
  PerThread& operator=(const PerThread&) = delete;
  ~PerThread() { destroyed() = true; }
  static bool& destroyed() {
    thread_local bool gone = false;
    return gone;
  }
  static Pool& of_thread() {
    thread_local Pool pool;
    return pool;
  }
};

// Arrays of released fields, per thread, for the next fields to take: a fresh array of a few
// megabytes costs a page fault per page and the kernel's zeroing, more than the march over it on
// the robot's maps. Bounded in count and bytes; arrays below kMinPooledBytes go back to malloc.
template <class V>
class ArrayPool : public PerThread<ArrayPool<V>> {
  using T = typename V::value_type;

 public:
  // An empty array with capacity >= n when one is pooled (the smallest such), else an empty one.
  V take(std::size_t n) {
    std::size_t best = arrays_.size();
    for (std::size_t k = 0; k < arrays_.size(); ++k) {
      if (arrays_[k].capacity() >= n &&
          (best == arrays_.size() || arrays_[k].capacity() < arrays_[best].capacity())) {
        best = k;
      }
    }
    if (best == arrays_.size()) return {};
    V v = std::move(arrays_[best]);
    arrays_.erase(arrays_.begin() + static_cast<std::ptrdiff_t>(best));
    bytes_ -= v.capacity() * sizeof(T);
    return v;
  }
  void give(V& v) {
    const std::size_t b = v.capacity() * sizeof(T);
    if (b < kMinPooledBytes || b > kMaxPooledBytes) return;
    // The oldest arrays make room (after a grid grew they are the too-small ones).
    while (!arrays_.empty() && (arrays_.size() >= kMaxArrays || bytes_ + b > kMaxPooledBytes)) {
      bytes_ -= arrays_.front().capacity() * sizeof(T);
      arrays_.erase(arrays_.begin());
    }
    v.clear();
    arrays_.push_back(std::move(v));
    bytes_ += b;
    v = V();
  }

 private:
  static constexpr std::size_t kMinPooledBytes = std::size_t{1} << 16;
  static constexpr std::size_t kMaxPooledBytes = std::size_t{96} << 20;
  static constexpr std::size_t kMaxArrays = 64;
  std::vector<V> arrays_;
  std::size_t bytes_ = 0;
};

// The heap-ordered march's queue storage (the ring's lists and the current heap) of released
// fields, per thread, kept with its capacity: a field's lists otherwise grow from nothing, one
// reallocation after another, on every solve.
template <class E>
class HeapStoragePool : public PerThread<HeapStoragePool<E>> {
 public:
  // Empty lists (n of them) and an empty heap, with the capacity of a released field's if any.
  void take(std::size_t n, std::vector<std::vector<E>>* lists, std::vector<E>* heap) {
    if (!stores_.empty()) {
      *lists = std::move(stores_.back().lists);
      *heap = std::move(stores_.back().heap);
      stores_.pop_back();
    }
    lists->resize(n);
  }
  void give(std::vector<std::vector<E>>& lists, std::vector<E>& heap) {
    if (lists.empty() || stores_.size() >= kMaxStores) return;
    std::size_t entries = heap.capacity();
    for (auto& l : lists) {
      l.clear();
      entries += l.capacity();
    }
    if (entries > kMaxEntries) return;
    heap.clear();
    stores_.push_back({std::move(lists), std::move(heap)});
  }

 private:
  struct Store {
    std::vector<std::vector<E>> lists;
    std::vector<E> heap;
  };
  static constexpr std::size_t kMaxStores = 8;
  static constexpr std::size_t kMaxEntries = std::size_t{1} << 18;  // 4 MiB of entries
  std::vector<Store> stores_;
};

// v resized to n copies of value, taking a pooled array when v has no room.
template <class V>
void assign_pooled(V& v, std::size_t n, typename V::value_type value) {
  if (v.capacity() < n && !ArrayPool<V>::destroyed()) v = ArrayPool<V>::of_thread().take(n);
  v.assign(n, value);
}

// v resized to n elements left unwritten (an UninitVector), taking a pooled array when v has no
// room.
template <class V>
void resize_pooled(V& v, std::size_t n) {
  if (v.capacity() < n && !ArrayPool<V>::destroyed()) v = ArrayPool<V>::of_thread().take(n);
  v.clear();
  v.resize(n);
}

template <class V>
void release_pooled(V& v) {
  if (!ArrayPool<V>::destroyed()) ArrayPool<V>::of_thread().give(v);
}
}  // namespace

TravelTimeField::TravelTimeField(const SpeedMap& speeds, FieldSources sources,
                                 TravelTimeOptions options)
    : grid_(speeds.grid()), options_(std::move(options)), sources_(std::move(sources)) {
  if (options_.order != 1 && options_.order != 2) {
    throw Error("travel time field: order must be 1 or 2, got " + std::to_string(options_.order));
  }
  if (std::isnan(options_.max_time_s)) throw Error("travel time field: max_time_s is NaN");
  allocate(speeds);
  initialise();
}

TravelTimeField::~TravelTimeField() {
  release_pooled(t_);
  release_pooled(state_);
  release_pooled(speed_class_);
  release_pooled(target_flag_);
  if (!HeapStoragePool<HeapEntry>::destroyed()) {
    HeapStoragePool<HeapEntry>::of_thread().give(buckets_, current_);
  }
}

void TravelTimeField::allocate(const SpeedMap& speeds) {
  // The box: passable cells, sources and targets (every other cell is blocked and never reached,
  // so the march over the box is the march over the whole grid, cell for cell; row-major order
  // and with it every tie is kept).
  Cell lo{0, 0}, hi{-1, -1};
  bool any = true;
  if (options_.crop_to_passable) {
    any = speeds.passable_bounds(&lo, &hi);
  } else {
    hi = {grid_.width - 1, grid_.height - 1};
    any = grid_.width > 0 && grid_.height > 0;
  }
  const auto include = [&](const Cell& c) {
    if (!grid_.contains(c)) return;
    if (!any) {
      lo = hi = c;
      any = true;
      return;
    }
    lo = {std::min(lo.x, c.x), std::min(lo.y, c.y)};
    hi = {std::max(hi.x, c.x), std::max(hi.y, c.y)};
  };
  for (const Eigen::Vector2d& p : sources_.points) include(grid_.cell_of(p));
  for (const Cell& c : sources_.cells) include(c);
  for (const Cell& c : options_.stop_at_cells) include(c);
  box_lo_ = any ? lo : Cell{0, 0};
  box_width_ = any ? hi.x - lo.x + 1 : 0;
  box_height_ = any ? hi.y - lo.y + 1 : 0;
  stride_ = box_width_ + 2 * kPad;
  const std::size_t n = static_cast<std::size_t>(stride_) * (box_height_ + 2 * kPad);
  // Until initialise(): t_ is +inf at passable cells and -inf at blocked ones (the border too),
  // the layout of the uniform march, written in the same pass as the classes.
  // The padding of t_ is written here, its cells in the pass below (no fill pass before it).
  resize_pooled(t_, n);
  const std::size_t pad_rows = static_cast<std::size_t>(kPad) * static_cast<std::size_t>(stride_);
  std::fill(t_.begin(), t_.begin() + static_cast<std::ptrdiff_t>(pad_rows), -kInf);
  std::fill(t_.end() - static_cast<std::ptrdiff_t>(pad_rows), t_.end(), -kInf);
  const int x0 = box_lo_.x, y0 = box_lo_.y;
  for (int y = y0; y < y0 + box_height_; ++y) {
    double* row = t_.data() + padded({x0, y});
    std::fill(row - kPad, row, -kInf);
    std::fill(row + box_width_, row + box_width_ + kPad, -kInf);
  }
  assign_pooled(state_, n, std::uint8_t{kBlocked});
  assign_pooled(speed_class_, n, std::uint8_t{0});
  palette_ = {kInf};
  palette_speed_ = {0.0};
  const std::vector<double>& sp = speeds.speeds();
  const auto speed_row = [&](int y) {
    return sp.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(grid_.width) + x0;
  };
  // Most maps have one passable speed: classify without branches (random clutter would
  // mispredict them), and per cell through the palette only if a second speed shows up. The
  // first passable cell of the box in row-major order is the grid's (the box holds them all).
  double first_speed = 0.0;
  for (int y = y0; y < y0 + box_height_ && !(first_speed > 0.0); ++y) {
    const double* row = speed_row(y);
    for (int x = 0; x < box_width_; ++x) {
      if (row[x] > 0.0) {
        first_speed = row[x];
        break;
      }
    }
  }
  const std::uint8_t first_class = first_speed > 0.0 ? speed_class(first_speed) : 0;
  std::uint64_t inf_bits;
  std::memcpy(&inf_bits, &kInf, sizeof inf_bits);
  bool mixed = false;
#if defined(__SSE2__)
  // Four cells at a time: the pass masks as two SSE2 pairs, the class and state bytes from a
  // table of the four pass bits (the same values as the scalar loop below).
  std::uint32_t cls_of[16], st_of[16];
  for (unsigned m = 0; m < 16; ++m) {
    std::uint8_t c[4], b[4];
    for (unsigned q = 0; q < 4; ++q) {
      const bool pass = (m >> q) & 1u;
      c[q] = pass ? first_class : std::uint8_t{0};
      b[q] = pass ? std::uint8_t{kUnknown} : std::uint8_t{kBlocked};
    }
    std::memcpy(&cls_of[m], c, 4);
    std::memcpy(&st_of[m], b, 4);
  }
  const __m128d vzero = _mm_setzero_pd();
  const __m128d vfirst = _mm_set1_pd(first_speed);
  const __m128d vinf = _mm_set1_pd(kInf);
  const __m128d vsign = _mm_set1_pd(-0.0);
  __m128d vmixed = _mm_setzero_pd();
#endif
  for (int y = y0; y < y0 + box_height_; ++y) {
    const double* row = speed_row(y);
    const std::size_t p0 = static_cast<std::size_t>(padded({x0, y}));
    std::uint8_t* cls = speed_class_.data() + p0;
    std::uint8_t* st = state_.data() + p0;
    double* t = t_.data() + p0;
    int x = 0;
#if defined(__SSE2__)
    for (; x + 4 <= box_width_; x += 4) {
      const __m128d s0 = _mm_loadu_pd(row + x), s1 = _mm_loadu_pd(row + x + 2);
      const __m128d p0m = _mm_cmpgt_pd(s0, vzero), p1m = _mm_cmpgt_pd(s1, vzero);
      vmixed = _mm_or_pd(vmixed, _mm_and_pd(p0m, _mm_cmpneq_pd(s0, vfirst)));
      vmixed = _mm_or_pd(vmixed, _mm_and_pd(p1m, _mm_cmpneq_pd(s1, vfirst)));
      // +inf where passable, -inf where not.
      _mm_storeu_pd(t + x, _mm_or_pd(vinf, _mm_andnot_pd(p0m, vsign)));
      _mm_storeu_pd(t + x + 2, _mm_or_pd(vinf, _mm_andnot_pd(p1m, vsign)));
      const unsigned m = static_cast<unsigned>(_mm_movemask_pd(p0m) | (_mm_movemask_pd(p1m) << 2));
      std::memcpy(cls + x, &cls_of[m], 4);
      std::memcpy(st + x, &st_of[m], 4);
    }
#endif
    for (; x < box_width_; ++x) {
      const bool pass = row[x] > 0.0;
      mixed |= pass & (row[x] != first_speed);
      const auto mask = static_cast<std::uint8_t>(-static_cast<int>(pass));
      cls[x] = static_cast<std::uint8_t>(first_class & mask);
      st[x] = static_cast<std::uint8_t>(kBlocked & ~mask);  // kUnknown is 0
      const std::uint64_t bits = inf_bits | (static_cast<std::uint64_t>(!pass) << 63);
      std::memcpy(t + x, &bits, sizeof bits);
    }
  }
#if defined(__SSE2__)
  mixed |= _mm_movemask_pd(vmixed) != 0;
#endif
  if (mixed) {
    for (int y = y0; y < y0 + box_height_; ++y) {
      const double* row = speed_row(y);
      std::int32_t pi = padded({x0, y});
      for (int x = 0; x < box_width_; ++x, ++pi) {
        const std::uint8_t k = speed_class(row[x]);
        speed_class_[pi] = k;
        state_[pi] = k != 0 ? kUnknown : kBlocked;
        t_[pi] = k != 0 ? kInf : -kInf;
      }
    }
  }
}

void TravelTimeField::grow_to_grid() {
  if (box_lo_.x == 0 && box_lo_.y == 0 && box_width_ == grid_.width &&
      box_height_ == grid_.height) {
    return;
  }
  // Cells outside the box are blocked and unreached: +inf (the layout after initialise()),
  // blocked, class 0, no target. Indices held elsewhere (sources, targets, the band's queue)
  // move to the new layout.
  const Cell old_lo = box_lo_;
  const std::int32_t old_stride = stride_;
  const int old_w = box_width_, old_h = box_height_;
  const auto moved = [&](std::int32_t i) {
    const int x = static_cast<int>(i % old_stride) - kPad + old_lo.x;
    const int y = static_cast<int>(i / old_stride) - kPad + old_lo.y;
    return static_cast<std::int32_t>((y + kPad) * (grid_.width + 2 * kPad) + (x + kPad));
  };
  detail::UninitVector<double> t;
  std::vector<std::uint8_t> state, cls, flag;
  const std::int32_t stride = grid_.width + 2 * kPad;
  const std::size_t n = static_cast<std::size_t>(stride) * (grid_.height + 2 * kPad);
  resize_pooled(t, n);
  std::fill(t.begin(), t.end(), kInf);
  assign_pooled(state, n, std::uint8_t{kBlocked});
  assign_pooled(cls, n, std::uint8_t{0});
  if (!target_flag_.empty()) assign_pooled(flag, n, std::uint8_t{0});
  for (int y = 0; y < old_h; ++y) {
    const std::int32_t from = (y + kPad) * old_stride + kPad;
    const std::int32_t to = moved(from);
    std::copy_n(t_.data() + from, old_w, t.data() + to);
    std::copy_n(state_.data() + from, old_w, state.data() + to);
    std::copy_n(speed_class_.data() + from, old_w, cls.data() + to);
    if (!flag.empty()) std::copy_n(target_flag_.data() + from, old_w, flag.data() + to);
  }
  for (auto& s : source_list_) s.first = moved(s.first);
  for (auto& i : targets_) i = moved(i);
  for (auto& e : current_) e.i = moved(e.i);
  for (auto& b : buckets_) {
    for (auto& e : b) e.i = moved(e.i);
  }
  for (auto& e : overflow_) e.i = moved(e.i);
  release_pooled(t_);
  release_pooled(state_);
  release_pooled(speed_class_);
  release_pooled(target_flag_);
  t_ = std::move(t);
  state_ = std::move(state);
  speed_class_ = std::move(cls);
  target_flag_ = std::move(flag);
  box_lo_ = {0, 0};
  box_width_ = grid_.width;
  box_height_ = grid_.height;
  stride_ = stride;
}

std::uint8_t TravelTimeField::speed_class(double speed_mps) {
  if (!(speed_mps > 0.0)) return 0;
  if (palette_speed_.size() > 1 && palette_speed_[1] == speed_mps) return 1;
  for (std::size_t k = 1; k < palette_speed_.size(); ++k) {
    if (palette_speed_[k] == speed_mps) return static_cast<std::uint8_t>(k);
  }
  if (palette_speed_.size() >= 256) {
    throw Error("travel time field: more than 255 distinct speeds in the speed map");
  }
  palette_speed_.push_back(speed_mps);
  palette_.push_back(grid_.resolution / speed_mps);
  return static_cast<std::uint8_t>(palette_.size() - 1);
}

double TravelTimeField::source_time(std::int32_t i) const {
  const auto it = std::lower_bound(
      source_list_.begin(), source_list_.end(), i,
      [](const std::pair<std::int32_t, double>& e, std::int32_t v) { return e.first < v; });
  return (it != source_list_.end() && it->first == i) ? it->second : kInf;
}

void TravelTimeField::initialise() {
  heap_reset_bucket_width();
  collect_sources();
  for (const Cell& c : options_.stop_at_cells) {
    if (!grid_.contains(c)) continue;
    if (target_flag_.empty()) assign_pooled(target_flag_, t_.size(), std::uint8_t{0});
    if (!target_flag_[padded(c)]) targets_.push_back(padded(c));
    target_flag_[padded(c)] = 1;
  }
  double* t = t_.data();
  std::uint8_t* state = state_.data();
  const std::size_t n = t_.size();
  // A full first-order march with one passable speed from passable sources (every map without
  // passable unknown cells): the bucketed march of fmm_uniform_march.cpp.
  const double max_s = options_.max_time_s;
  bool uniform = options_.order == 1 && palette_.size() == 2 &&
                 (max_s == kInf || options_.match_unbounded) && targets_.empty();
  for (const auto& src : source_list_) uniform = uniform && speed_class_[src.first] != 0;
  if (!uniform) {
    for (std::size_t k = 0; k < n; ++k) t[k] = std::fabs(t[k]);  // +inf everywhere
    seed_sources();
    march(false, -kInf);
    return;
  }
  // The seeds in the order the band would hand them out (time, then index).
  std::vector<std::pair<std::int32_t, double>> seeds = source_list_;
  std::sort(seeds.begin(), seeds.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second < b.second : a.first < b.first;
  });
  const detail::UniformMarchResult r = detail::uniform_march(t, stride_, palette_[1], seeds, max_s);
  if (max_s < kInf) {
    // Stopped past max_time_s: times up to it are final and frozen, later ones form the band
    // (tentative, as the heap-ordered march would leave them for extend_to()).
    frozen_max_s_ = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double v = std::fabs(t[k]);
      t[k] = v;
      if (v <= max_s) {
        state[k] = kFrozen;
        frozen_max_s_ = std::max(frozen_max_s_, v);
      }
    }
    current_bucket_ = bucket_of(frozen_max_s_);
    band_cells_ = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (t[k] > max_s && t[k] < kInf) {
        state[k] = kBand;
        ++band_cells_;
        heap_push(static_cast<std::int32_t>(k), t[k]);
      }
    }
    return;
  }
  // Back to +inf at blocked cells (reached times are >= 0); reached cells are frozen.
  std::size_t k0 = 0;
#if defined(__SSE2__)
  {
    // Four cells at a time: |t| as two SSE2 pairs, the state bytes blended through a table of
    // the four "reached" bits (the same values as the scalar loop below).
    std::uint32_t keep_of[16], frozen_of[16];
    for (unsigned m = 0; m < 16; ++m) {
      std::uint8_t keep[4], fz[4];
      for (unsigned q = 0; q < 4; ++q) {
        const bool reached = (m >> q) & 1u;
        keep[q] = reached ? std::uint8_t{0} : std::uint8_t{0xff};
        fz[q] = reached ? std::uint8_t{kFrozen} : std::uint8_t{0};
      }
      std::memcpy(&keep_of[m], keep, 4);
      std::memcpy(&frozen_of[m], fz, 4);
    }
    const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    const __m128d vinf = _mm_set1_pd(kInf);
    for (; k0 + 4 <= n; k0 += 4) {
      const __m128d v0 = _mm_and_pd(_mm_loadu_pd(t + k0), abs_mask);
      const __m128d v1 = _mm_and_pd(_mm_loadu_pd(t + k0 + 2), abs_mask);
      _mm_storeu_pd(t + k0, v0);
      _mm_storeu_pd(t + k0 + 2, v1);
      const unsigned m = static_cast<unsigned>(_mm_movemask_pd(_mm_cmplt_pd(v0, vinf)) |
                                               (_mm_movemask_pd(_mm_cmplt_pd(v1, vinf)) << 2));
      std::uint32_t st;
      std::memcpy(&st, state + k0, 4);
      st = (st & keep_of[m]) | frozen_of[m];
      std::memcpy(state + k0, &st, 4);
    }
  }
#endif
  for (std::size_t k = k0; k < n; ++k) {
    const double v = std::fabs(t[k]);
    t[k] = v;
    const auto reached = static_cast<std::uint8_t>(-static_cast<int>(v < kInf));
    state[k] = static_cast<std::uint8_t>((state[k] & ~reached) | (kFrozen & reached));
  }
  band_cells_ = 0;
  frozen_max_s_ = r.frozen_max_s;
  // The heap's current bucket where a heap-ordered march would have left it: later updates push
  // times up to about frozen_max_s_, which then go straight into the current heap.
  current_bucket_ = bucket_of(frozen_max_s_);
}

void TravelTimeField::collect_sources() {
  double nominal_slowness = kInf;
  for (std::size_t k = 1; k < palette_.size(); ++k) {
    nominal_slowness = std::min(nominal_slowness, palette_[k]);
  }
  if (!std::isfinite(nominal_slowness)) nominal_slowness = grid_.resolution;
  std::vector<std::pair<std::int32_t, double>> seeds;
  for (const Eigen::Vector2d& p : sources_.points) {
    const Cell c = grid_.cell_of(p);
    if (!grid_.contains(c)) continue;
    const std::int32_t i = padded(c);
    const double slow = speed_class_[i] != 0 ? slowness(i) : nominal_slowness;
    seeds.emplace_back(i, (p - grid_.center_of(c)).norm() / grid_.resolution * slow);
  }
  for (const Cell& c : sources_.cells) {
    if (grid_.contains(c)) seeds.emplace_back(padded(c), 0.0);
  }
  std::sort(seeds.begin(), seeds.end());  // by index, then time: keep the first (smallest)
  source_list_.clear();
  for (const auto& s : seeds) {
    if (source_list_.empty() || source_list_.back().first != s.first) source_list_.push_back(s);
  }
}

void TravelTimeField::seed_sources() {
  // Sources enter the band at their initial time (passable or not); a source cell's time is the
  // smaller of that and what the wave from other sources brings.
  for (const auto& [i, t] : source_list_) {
    if (state_[i] == kBlocked) state_[i] = kUnknown;
    push_or_decrease(i, t);
  }
}

// Upwind solve of eq. 3.1 (first order) or its second-order variant at padded cell i from the
// frozen and band neighbours. Returns kInf when no neighbour has a time.
double TravelTimeField::solve_cell(std::int32_t i) const {
  const double h = slowness(i);  // s per cell
  const double* t = t_.data();
  const double ax = std::min(t[i - 1], t[i + 1]);
  const double ay = std::min(t[i - stride_], t[i + stride_]);
  // Both axes upwind (eq. 3.2 with dx = dy) when they differ by less than h, else one-sided
  // (eq. 3.3 / 3.4); selected without a branch (inf and NaN fall to the one-sided case).
  const double a = std::min(ax, ay), b = std::max(ax, ay);
  const double d = b - a;
  const double two_sided = 0.5 * (a + b + std::sqrt(std::max(2.0 * h * h - d * d, 0.0)));
  const double first = d < h ? two_sided : a + h;
  if (options_.order == 1) return first;
  // Second order: per axis, the upwind side; (3T - 4T1 + T2) / 2 when T2 is frozen and <= T1.
  double qa = 0.0, qb = 0.0, qc = -h * h;
  double max_c = -kInf;
  auto add_axis = [&](std::int32_t step) {
    const double tm = t[i - step], tp = t[i + step];
    double t1, t2;
    if (tm <= tp) {
      t1 = tm;
      t2 = t[i - 2 * step];
    } else {
      t1 = tp;
      t2 = t[i + 2 * step];
    }
    if (!std::isfinite(t1) || !(t1 < first)) return;  // axis not upwind
    if (std::isfinite(t2) && t2 <= t1) {
      const double c = (4.0 * t1 - t2) / 3.0;
      constexpr double w = 9.0 / 4.0;
      qa += w;
      qb += -2.0 * w * c;
      qc += w * c * c;
      max_c = std::max(max_c, c);
    } else {
      qa += 1.0;
      qb += -2.0 * t1;
      qc += t1 * t1;
      max_c = std::max(max_c, t1);
    }
  };
  add_axis(1);
  add_axis(stride_);
  if (qa == 0.0) return first;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) return first;
  const double root = (-qb + std::sqrt(disc)) / (2.0 * qa);
  if (!(root >= max_c) || !(root <= first)) return first;
  return root;
}

namespace {
struct LaterFirst {
  template <typename E>
  bool operator()(const E& a, const E& b) const {
    return a.t > b.t || (a.t == b.t && a.i > b.i);
  }
};
}  // namespace

void TravelTimeField::heap_reset_bucket_width() {
  // Band times span at most the largest slowness above the smallest; buckets of 1/256 of the
  // smallest slowness keep the current heap small.
  double min_slow = kInf;
  for (std::size_t k = 1; k < palette_.size(); ++k) min_slow = std::min(min_slow, palette_[k]);
  if (!std::isfinite(min_slow)) min_slow = grid_.resolution;
  bucket_s_ = min_slow / 256.0;
  buckets_per_s_ = 1.0 / bucket_s_;
  if (buckets_.empty() && current_.empty() && !HeapStoragePool<HeapEntry>::destroyed()) {
    HeapStoragePool<HeapEntry>::of_thread().take(kBuckets, &buckets_, &current_);
  }
  buckets_.resize(kBuckets);
}

void TravelTimeField::heap_push(std::int32_t i, double t) {
  const std::int64_t b = bucket_of(t);
  if (b <= current_bucket_) {
    current_.push_back({t, i});
    std::push_heap(current_.begin(), current_.end(), LaterFirst{});
  } else if (b < current_bucket_ + kBuckets) {
    buckets_[static_cast<std::size_t>(b & (kBuckets - 1))].push_back({t, i});
    ++ring_entries_;
  } else {
    overflow_.push_back({t, i});
    overflow_min_bucket_ = std::min(overflow_min_bucket_, b);
  }
}

bool TravelTimeField::heap_top(HeapEntry* top) {
  for (;;) {
    while (!current_.empty()) {
      const HeapEntry& e = current_.front();
      if (state_[e.i] == kBand && t_[e.i] == e.t) {
        *top = e;
        return true;
      }
      heap_pop_top();  // stale
    }
    if (ring_entries_ == 0) {
      if (overflow_.empty()) return false;
      // Jump to the earliest overflow time.
      current_bucket_ = std::max(current_bucket_, overflow_min_bucket_ - 1);
    }
    if (!overflow_.empty() && current_bucket_ + kBuckets > overflow_min_bucket_) {
      // The ring reaches the earliest overflow entries: move what fits onto it.
      std::vector<HeapEntry> rest;
      rest.swap(overflow_);
      overflow_min_bucket_ = std::numeric_limits<std::int64_t>::max();
      for (const HeapEntry& e : rest) {
        if (state_[e.i] == kBand && t_[e.i] == e.t) heap_push(e.i, e.t);
      }
      continue;
    }
    ++current_bucket_;
    std::vector<HeapEntry>& b =
        buckets_[static_cast<std::size_t>(current_bucket_ & (kBuckets - 1))];
    if (b.empty()) continue;
    ring_entries_ -= b.size();
    current_.swap(b);
    std::make_heap(current_.begin(), current_.end(), LaterFirst{});
  }
}

void TravelTimeField::heap_pop_top() {
  std::pop_heap(current_.begin(), current_.end(), LaterFirst{});
  current_.pop_back();
}

void TravelTimeField::push_or_decrease(std::int32_t i, double t) {
  if (!(t < t_[i])) return;
  if (state_[i] != kBand) {
    state_[i] = kBand;
    ++band_cells_;
  }
  t_[i] = t;
  heap_push(i, t);
}

bool TravelTimeField::stop_now(double top_t, double floor_s) const {
  if (top_t > options_.max_time_s) return true;
  return !targets_.empty() && targets_left_ == 0 && top_t > floor_s;
}

void TravelTimeField::march(bool reopen, double floor_s) {
  targets_left_ = 0;
  for (std::int32_t i : targets_) {
    if (state_[i] == kUnknown || state_[i] == kBand) ++targets_left_;
  }
  const std::int32_t off[4] = {1, -1, stride_, -stride_};
  // One passable speed (the common case, and the benchmarks'): a specialised fresh march, also
  // from sources on impassable cells (a desk's outline): solve_cell() never lowers a class-0
  // cell (its slowness is inf), so the loop below skips them by class, sources included.
  const bool uniform = !reopen && options_.order == 1 && palette_.size() == 2;
  const double h = palette_.size() > 1 ? palette_[1] : kInf;
  const double two_h2 = 2.0 * h * h;
  double* t = t_.data();
  std::uint8_t* state = state_.data();
  const std::uint8_t* cls = speed_class_.data();
  const std::int32_t stride = stride_;
  HeapEntry top;
  while (heap_top(&top)) {
    const std::int32_t i = top.i;
    const double ti = t_[i];
    if (stop_now(ti, floor_s)) break;
    heap_pop_top();
    state_[i] = kFrozen;
    --band_cells_;
    if (ti > frozen_max_s_) frozen_max_s_ = ti;
    if (!target_flag_.empty() && target_flag_[i] && targets_left_ > 0) --targets_left_;
    if (uniform) {
      // Fresh march with one passable speed and order 1: the upwind solve of solve_cell()
      // inlined with a constant slowness (the same arithmetic, so the same bits); impassable
      // cells, sources among them, are told by their speed class (solve_cell() gives them inf).
      for (std::int32_t o : off) {
        const std::int32_t n = i + o;
        const double tn = t[n];
        if (tn <= ti || cls[n] == 0) continue;
        const double ax = std::min(t[n - 1], t[n + 1]);
        const double ay = std::min(t[n - stride], t[n + stride]);
        const double a = std::min(ax, ay), b = std::max(ax, ay);
        const double d = b - a;
        const double two_sided = 0.5 * (a + b + std::sqrt(std::max(two_h2 - d * d, 0.0)));
        const double cand = d < h ? two_sided : a + h;  // a select, not a branch
        if (cand < tn) {
          if (tn == kInf) {
            state[n] = kBand;
            ++band_cells_;
          }
          t[n] = cand;
          heap_push(n, cand);
        }
      }
      continue;
    }
    if (!reopen) {
      // Fresh march: a neighbour at or below ti is frozen (a band time equal to ti cannot drop);
      // blocked cells solve to inf and are never pushed, so no state is read here.
      for (std::int32_t o : off) {
        const std::int32_t n = i + o;
        const double tn = t_[n];
        if (tn <= ti) continue;
        const double cand = solve_cell(n);
        if (cand < tn) {
          if (tn == kInf) {
            state_[n] = kBand;
            ++band_cells_;
          }
          t_[n] = cand;
          heap_push(n, cand);
        }
      }
      continue;
    }
    for (std::int32_t o : off) {
      const std::int32_t n = i + o;
      const std::uint8_t st = state_[n];
      if (st == kBlocked) continue;
      if (st == kFrozen) {
        if (!reopen) continue;
        const double cand = solve_cell(n);
        if (cand < t_[n] - kReopenTolerance * (1.0 + t_[n])) {
          t_[n] = kInf;
          push_or_decrease(n, cand);
          ++reopened_count_;
          if (!target_flag_.empty() && target_flag_[n]) ++targets_left_;
        }
        continue;
      }
      push_or_decrease(n, solve_cell(n));
    }
  }
}

void TravelTimeField::extend_to(double max_time_s) {
  if (std::isnan(max_time_s)) throw Error("travel time field: max_time_s is NaN");
  options_.max_time_s = max_time_s;
  march(false, frozen_max_s_);
}

bool TravelTimeField::affected_by(const std::vector<std::size_t>& changed) const {
  const int reach = options_.order == 2 ? 2 : 1;
  const auto reached = [&](const Cell& c) {
    if (!in_box(c)) return false;  // blocked, unreached
    const std::uint8_t st = state_[padded(c)];
    return st == kFrozen || st == kBand;
  };
  for (std::size_t idx : changed) {
    const Cell c = grid_.cell_at(idx);
    for (int d = -reach; d <= reach; ++d) {
      if (reached({c.x + d, c.y}) || reached({c.x, c.y + d})) return true;
    }
  }
  return false;
}

FieldUpdateStats TravelTimeField::update(const SpeedMap& speeds) {
  if (!(speeds.grid() == grid_)) throw Error("travel time field: update with a different grid");
  std::vector<std::size_t> changed;
  const std::vector<double>& sp = speeds.speeds();
  for (int y = 0; y < grid_.height; ++y) {
    for (int x = 0; x < grid_.width; ++x) {
      const std::size_t idx = static_cast<std::size_t>(y) * grid_.width + x;
      const double old = in_box({x, y}) ? palette_speed_[speed_class_[padded({x, y})]] : 0.0;
      if (std::max(sp[idx], 0.0) != old) changed.push_back(idx);
    }
  }
  return update(speeds, changed);
}

FieldUpdateStats TravelTimeField::update(const SpeedMap& speeds,
                                         const std::vector<std::size_t>& changed) {
  if (!(speeds.grid() == grid_)) throw Error("travel time field: update with a different grid");
  FieldUpdateStats stats;
  if (options_.order == 2) {
    // The second-order stencil is not monotone, so the fixed-point argument behind the
    // incremental update does not hold: solve afresh.
    *this = TravelTimeField(speeds, std::move(sources_), std::move(options_));
    stats.changed_cells = changed.size();
    stats.fresh_solve = true;
    return stats;
  }
  // A cell outside the box that became passable: the arrays cover the whole grid from now on.
  for (std::size_t idx : changed) {
    if (!in_box(grid_.cell_at(idx))) {
      grow_to_grid();
      break;
    }
  }
  // Old times of reached cells (frozen or band), inf elsewhere.
  auto old_value = [&](std::int32_t i) {
    return (state_[i] == kFrozen || state_[i] == kBand) ? t_[i] : kInf;
  };
  std::vector<std::int32_t> slower, faster;
  std::vector<std::uint8_t> new_class;
  for (std::size_t idx : changed) {
    const std::int32_t i = padded(grid_.cell_at(idx));
    const std::uint8_t k = speed_class(speeds.speed_mps(idx));
    const double s_new = palette_[k], s_old = slowness(i);
    if (s_new == s_old) continue;
    ++stats.changed_cells;
    (s_new > s_old ? slower : faster).push_back(i);
  }
  const double floor_s = frozen_max_s_;
  const std::int32_t off[4] = {1, -1, stride_, -stride_};
  // 1. Invalidate: cells reachable from slower cells along strictly increasing old times (a
  // superset of the cells whose upwind solve used them, transitively). Marked cells keep their
  // old time in t_ until the reset below.
  std::vector<std::int32_t> invalid;
  auto mark = [&](std::int32_t i) {
    if (state_[i] == kBand) --band_cells_;
    state_[i] = kMarked;
    invalid.push_back(i);
  };
  for (std::int32_t i : slower) {
    if (state_[i] == kFrozen || state_[i] == kBand) mark(i);
  }
  for (std::size_t k = 0; k < invalid.size(); ++k) {
    const std::int32_t u = invalid[k];
    const double tu = t_[u];
    for (std::int32_t o : off) {
      const std::int32_t n = u + o;
      if (!(old_value(n) > tu) || !std::isfinite(old_value(n))) continue;
      mark(n);
    }
  }
  stats.invalidated_cells = invalid.size();
  // 2. New speeds; invalid cells back to Unknown (or Blocked); stale heap entries are skipped.
  for (std::size_t idx : changed) {
    const std::int32_t i = padded(grid_.cell_at(idx));
    speed_class_[i] = speed_class(speeds.speed_mps(idx));
    if (is_source(i)) continue;  // sources stay in the march whatever their speed
    if (speed_class_[i] == 0) {
      if (state_[i] == kBand) --band_cells_;  // reached blocked cells are marked already
      if (state_[i] != kMarked) {
        state_[i] = kBlocked;
        t_[i] = kInf;
      }
    } else if (state_[i] == kBlocked) {
      state_[i] = kUnknown;
    }
  }
  for (std::int32_t i : invalid) {
    t_[i] = kInf;
    state_[i] = (speed_class_[i] != 0 || is_source(i)) ? kUnknown : kBlocked;
  }
  // 3. Seeds: the invalidated region's border with the valid region, and the faster cells
  // (re-opened if their frozen time would drop).
  auto reseed = [&](std::int32_t i) {
    const std::uint8_t st = state_[i];
    if (st == kBlocked) return;
    const double cand = std::min(solve_cell(i), source_time(i));
    if (st == kFrozen) {
      if (cand < t_[i] - kReopenTolerance * (1.0 + t_[i])) {
        t_[i] = kInf;
        state_[i] = kUnknown;
        push_or_decrease(i, cand);
        ++stats.reopened_cells;
      }
      return;
    }
    push_or_decrease(i, cand);
  };
  for (std::int32_t i : invalid) reseed(i);
  for (std::int32_t i : faster) reseed(i);
  // 4. March with re-opening until the band passes the level reached before the change.
  const std::size_t reopened_before = reopened_count_;
  march(true, floor_s);
  stats.reopened_cells += reopened_count_ - reopened_before;
  return stats;
}

double TravelTimeField::time_at(const Cell& c) const {
  if (!in_box(c)) return kInf;  // outside the box: blocked, unreached
  const std::int32_t i = padded(c);
  return state_[i] == kFrozen ? t_[i] : kInf;
}

double TravelTimeField::time_at(const Eigen::Vector2d& p) const {
  const Cell own = grid_.cell_of(p);
  const double t_own = time_at(own);
  if (!(t_own < kInf)) return kInf;
  const double u = (p.x() - grid_.origin_x) / grid_.resolution - 0.5;
  const double v = (p.y() - grid_.origin_y) / grid_.resolution - 0.5;
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double fx = u - x0, fy = v - y0;
  double sum = 0.0, wsum = 0.0;
  for (int dy = 0; dy <= 1; ++dy) {
    for (int dx = 0; dx <= 1; ++dx) {
      const double w = (dx ? fx : 1.0 - fx) * (dy ? fy : 1.0 - fy);
      const double t = time_at(Cell{x0 + dx, y0 + dy});
      if (w > 0.0 && t < kInf) {
        sum += w * t;
        wsum += w;
      }
    }
  }
  return wsum > 0.0 ? sum / wsum : t_own;
}

std::vector<double> TravelTimeField::times() const {
  std::vector<double> out(grid_.size(), kInf);
  for (int y = box_lo_.y; y < box_lo_.y + box_height_; ++y) {
    std::int32_t pi = padded({box_lo_.x, y});
    double* row = out.data() + static_cast<std::size_t>(y) * grid_.width + box_lo_.x;
    for (int x = 0; x < box_width_; ++x, ++pi) {
      if (state_[pi] == kFrozen) row[x] = t_[pi];
    }
  }
  return out;
}

std::size_t TravelTimeField::reachable_cells() const {
  std::size_t n = 0;
  for (int y = box_lo_.y; y < box_lo_.y + box_height_; ++y) {
    std::int32_t pi = padded({box_lo_.x, y});
    for (int x = 0; x < box_width_; ++x, ++pi) n += state_[pi] == kFrozen ? 1 : 0;
  }
  return n;
}

std::optional<std::vector<Eigen::Vector2d>> TravelTimeField::path_from(
    const Eigen::Vector2d& p) const {
  const Cell start = grid_.cell_of(p);
  if (!(time_at(start) < kInf)) return std::nullopt;
  // Discrete steepest descent: every reached non-source cell has a 4-neighbour with a smaller
  // time (the one its upwind solve used), so this ends at a source.
  std::vector<Cell> cells{start};
  std::int32_t i = padded(start);
  const double kDiag = std::sqrt(2.0);
  while (!is_source(i)) {
    std::int32_t best = -1;
    double best_slope = 0.0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const std::int32_t n = i + dx + dy * stride_;
        if (state_[n] != kFrozen) continue;
        if (dx != 0 && dy != 0) {
          // No corner cutting: both orthogonal cells must be passable (or sources).
          const std::int32_t a = i + dx, b = i + dy * stride_;
          if (state_[a] == kBlocked || state_[b] == kBlocked) continue;
          if (speed_class_[a] == 0 && !is_source(a)) continue;
          if (speed_class_[b] == 0 && !is_source(b)) continue;
        }
        const double slope = (t_[n] - t_[i]) / ((dx != 0 && dy != 0) ? kDiag : 1.0);
        if (slope < best_slope) {
          best_slope = slope;
          best = n;
        }
      }
    }
    if (best < 0) break;  // a local minimum can only be a source; guard anyway
    i = best;
    cells.push_back(unpadded(i));
  }
  // End point: the source point in the last cell, else that cell's centre.
  Eigen::Vector2d end = grid_.center_of(cells.back());
  for (const Eigen::Vector2d& sp : sources_.points) {
    if (grid_.cell_of(sp) == cells.back()) end = sp;
  }
  std::vector<Eigen::Vector2d> raw;
  raw.push_back(p);
  for (std::size_t k = 1; k + 1 < cells.size(); ++k) raw.push_back(grid_.center_of(cells[k]));
  raw.push_back(end);
  // Shorten: keep the farthest point reachable by a straight segment through passable cells
  // (sources allowed at the end of the path).
  auto clear = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    for (const Cell& c : cells_on_segment(grid_, a, b)) {
      if (!in_box(c)) return false;  // outside the grid, or blocked
      const std::int32_t k = padded(c);
      if (speed_class_[k] == 0 && !is_source(k)) return false;
    }
    return true;
  };
  std::vector<Eigen::Vector2d> out{raw.front()};
  std::size_t k = 0;
  while (k + 1 < raw.size()) {
    std::size_t next = k + 1;
    while (next + 1 < raw.size() && clear(raw[k], raw[next + 1])) ++next;
    out.push_back(raw[next]);
    k = next;
  }
  return out;
}

}  // namespace coseek::geometry
