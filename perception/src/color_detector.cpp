#include "coseek/perception/color_detector.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/geometry/pointing.hpp"

namespace coseek::perception {
namespace {

void check_range(const HsvRange& r, const char* name) {
  const std::string n(name);
  if (r.hue_min < 0 || r.hue_min > 179 || r.hue_max < 0 || r.hue_max > 179) {
    throw Error("ColorDetectorOptions." + n + ": hue bounds must lie in [0, 179]");
  }
  if (r.saturation_min < 0 || r.saturation_min > 255 || r.value_min < 0 || r.value_min > 255) {
    throw Error("ColorDetectorOptions." + n +
                ": saturation and value minimums must lie in [0, 255]");
  }
}

void check_probability(double p, const char* name) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw Error(std::string("ColorDetectorOptions.") + name + " must lie in [0, 1]");
  }
}

// Buffers reused across calls on one thread (no allocation and page faults per frame).
struct Workspace {
  cv::Mat hsv, mask, high, opened, labels, stats, centroids;
  cv::Mat rgb_even, hsv_even;  // the even pixels (2u, 2v) only
};
Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

// Binary mask (255 inside) of the pixels in `range`, hue wrapping around 0 when min > max.
void in_hsv_range(const cv::Mat& hsv, const HsvRange& range, cv::Mat& mask, cv::Mat& high) {
  if (range.hue_min <= range.hue_max) {
    cv::inRange(hsv, cv::Scalar(range.hue_min, range.saturation_min, range.value_min),
                cv::Scalar(range.hue_max, 255, 255), mask);
  } else {
    cv::inRange(hsv, cv::Scalar(range.hue_min, range.saturation_min, range.value_min),
                cv::Scalar(179, 255, 255), high);
    cv::inRange(hsv, cv::Scalar(0, range.saturation_min, range.value_min),
                cv::Scalar(range.hue_max, 255, 255), mask);
    cv::bitwise_or(mask, high, mask);
  }
}

[[nodiscard]] bool valid_depth(float z) { return std::isfinite(z) && z > 0.0f; }

// One connected component and what the depth image says about it.
struct Region {
  PixelBox bbox;
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  int pixel_count = 0;
  std::vector<std::uint32_t> pixels;
  std::vector<float> depths;                            // valid depths (target)
  Eigen::Vector3d world_sum = Eigen::Vector3d::Zero();  // sum of back-projected points (person)
  int valid = 0;
};

// Where the opened mask of each range can be non-zero, from the HSV of the even pixels: with an
// opening of side k >= 2 every pixel that survives lies in a k x k square of in-range pixels,
// which holds an even pixel, so the surviving pixels lie within k - 1 of the even in-range pixels'
// bounding box. Empty when no even pixel is in range. Both ranges in one pass over the pixels,
// with the test of in_hsv_range (each channel inside its bounds, inclusive; a wrapping hue range
// is the union of its two intervals) as one table per channel: bit r set where the value passes
// range r.
std::array<cv::Rect, 2> candidate_boxes(const cv::Mat& hsv_even,
                                        const std::array<const HsvRange*, 2>& ranges, int kernel_px,
                                        int width, int height) {
  std::array<std::uint8_t, 256> hue{}, saturation{}, value{};
  for (int r = 0; r < 2; ++r) {
    const HsvRange& range = *ranges[r];
    const auto bit = static_cast<std::uint8_t>(1u << r);
    for (int x = 0; x < 256; ++x) {
      const bool h = range.hue_min <= range.hue_max
                         ? x >= range.hue_min && x <= range.hue_max
                         : (x >= range.hue_min && x <= 179) || x <= range.hue_max;
      if (h) hue[x] |= bit;
      if (x >= range.saturation_min) saturation[x] |= bit;
      if (x >= range.value_min) value[x] |= bit;
    }
  }
  std::array<int, 2> x_lo{hsv_even.cols, hsv_even.cols}, x_hi{-1, -1};
  std::array<int, 2> y_lo{hsv_even.rows, hsv_even.rows}, y_hi{-1, -1};
  for (int y = 0; y < hsv_even.rows; ++y) {
    const std::uint8_t* px = hsv_even.ptr<std::uint8_t>(y);
    for (int x = 0; x < hsv_even.cols; ++x, px += 3) {
      const unsigned in = hue[px[0]] & saturation[px[1]] & value[px[2]];
      if (in == 0) continue;
      for (int r = 0; r < 2; ++r) {
        if (!(in & (1u << r))) continue;
        x_lo[r] = std::min(x_lo[r], x);
        x_hi[r] = std::max(x_hi[r], x);
        y_lo[r] = std::min(y_lo[r], y);
        y_hi[r] = y;
      }
    }
  }
  std::array<cv::Rect, 2> out;
  for (int r = 0; r < 2; ++r) {
    if (x_hi[r] < 0) continue;
    const int x0 = std::max(0, 2 * x_lo[r] - (kernel_px - 1));
    const int y0 = std::max(0, 2 * y_lo[r] - (kernel_px - 1));
    const int x1 = std::min(width - 1, 2 * x_hi[r] + (kernel_px - 1));
    const int y1 = std::min(height - 1, 2 * y_hi[r] + (kernel_px - 1));
    out[r] = {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  }
  return out;
}

// The components of the pixels in `range`, opened, with at least `min_area` pixels, in label
// (raster) order. Opening and labelling run only on the bounding box of the mask (padded by the
// kernel), which gives the same result as on the whole image. With a candidate box (an opening
// of side >= 2) the mask is computed inside it only and zero outside: in-range pixels outside it
// cannot survive the opening, so the components are the same.
std::vector<Region> regions_of(const cv::Mat& hsv, const HsvRange& range, int kernel_px,
                               int min_area, const RgbdFrame& frame, bool person, bool keep_pixels,
                               const cv::Rect* candidates) {
  Workspace& ws = workspace();
  if (candidates != nullptr) {
    if (candidates->empty()) return {};
    ws.mask.create(hsv.rows, hsv.cols, CV_8UC1);
    ws.mask.setTo(0);
    ws.high.create(hsv.rows, hsv.cols, CV_8UC1);
    cv::Mat mask_box = ws.mask(*candidates), high_box = ws.high(*candidates);
    in_hsv_range(hsv(*candidates), range, mask_box, high_box);
  } else {
    in_hsv_range(hsv, range, ws.mask, ws.high);
  }
  if (cv::countNonZero(ws.mask) < min_area) return {};
  cv::Rect roi = cv::boundingRect(ws.mask);
  const int pad = std::max(kernel_px, 1);
  roi.x -= pad;
  roi.y -= pad;
  roi.width += 2 * pad;
  roi.height += 2 * pad;
  roi &= cv::Rect(0, 0, ws.mask.cols, ws.mask.rows);
  const cv::Mat sub = ws.mask(roi);
  const cv::Mat* mask = &sub;
  if (kernel_px > 1) {
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(kernel_px, kernel_px));
    cv::morphologyEx(sub, ws.opened, cv::MORPH_OPEN, kernel);
    mask = &ws.opened;
  }
  cv::Mat& labels = ws.labels;
  cv::Mat& stats = ws.stats;
  cv::Mat& centroids = ws.centroids;
  const int n = cv::connectedComponentsWithStats(*mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Region> out;
  const bool has_depth = !frame.depth_m.empty();
  const CameraIntrinsics& k = frame.intrinsics;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area) continue;
    Region r;
    const int left = stats.at<int>(i, cv::CC_STAT_LEFT), top = stats.at<int>(i, cv::CC_STAT_TOP);
    r.bbox.u_min = roi.x + left;
    r.bbox.v_min = roi.y + top;
    r.bbox.u_max = r.bbox.u_min + stats.at<int>(i, cv::CC_STAT_WIDTH) - 1;
    r.bbox.v_max = r.bbox.v_min + stats.at<int>(i, cv::CC_STAT_HEIGHT) - 1;
    r.centroid_px = {roi.x + centroids.at<double>(i, 0), roi.y + centroids.at<double>(i, 1)};
    r.pixel_count = area;
    if (keep_pixels) r.pixels.reserve(static_cast<std::size_t>(area));
    for (int v = r.bbox.v_min; v <= r.bbox.v_max; ++v) {
      const int* row = labels.ptr<int>(v - roi.y);
      for (int u = r.bbox.u_min; u <= r.bbox.u_max; ++u) {
        if (row[u - roi.x] != i) continue;
        const std::size_t idx = frame.pixel(u, v);
        if (keep_pixels) r.pixels.push_back(static_cast<std::uint32_t>(idx));
        if (!has_depth) continue;
        const float z = frame.depth_m[idx];
        if (!valid_depth(z)) continue;
        ++r.valid;
        if (person) {
          r.world_sum += frame.world_T_camera * k.back_project(u, v, z);
        } else {
          r.depths.push_back(z);
        }
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

double confidence_of(int pixel_count, int min_area) {
  const double n = pixel_count;
  return n / (n + std::max(1, min_area));
}

Detection to_detection(Region&& r, DetectionKind kind, int min_area, bool keep_pixels) {
  Detection d;
  d.kind = kind;
  d.bbox = r.bbox;
  d.centroid_px = r.centroid_px;
  d.pixel_count = r.pixel_count;
  d.valid_depth_pixels = r.valid;
  d.confidence = confidence_of(r.pixel_count, min_area);
  if (keep_pixels) d.pixels = std::move(r.pixels);
  return d;
}

}  // namespace

std::string_view to_string(DetectionKind kind) {
  switch (kind) {
    case DetectionKind::kTarget:
      return "target";
    case DetectionKind::kPerson:
      return "person";
  }
  return "unknown";
}

ColorDetector::ColorDetector(ColorDetectorOptions options) : options_(std::move(options)) {
  // OpenCV's own thread pool (TBB on Debian) off, once per process, before any detection: a
  // detector works on one frame at a time in the caller's thread (parallel runs are parallel
  // trials, each on its own thread), so the pool's workers only compete for those cores and spin
  // in sched_yield between the small per-frame calls. Serial calls give the same results.
  // Process-wide and not safe while OpenCV runs parallel work, hence here and only once.
  static std::once_flag serial_opencv;
  std::call_once(serial_opencv, [] { cv::setNumThreads(0); });
  check_range(options_.target, "target");
  check_range(options_.person, "person");
  check_probability(options_.target_miss_probability, "target_miss_probability");
  check_probability(options_.person_miss_probability, "person_miss_probability");
  if (options_.target_min_area_px < 1 || options_.person_min_area_px < 1) {
    throw Error("ColorDetectorOptions: minimum areas must be at least 1 pixel");
  }
  if (!(options_.person_merge_distance_m >= 0.0) || !(options_.person_body_radius_m >= 0.0)) {
    throw Error(
        "ColorDetectorOptions: person_merge_distance_m and person_body_radius_m must be >= 0");
  }
}

std::vector<Detection> ColorDetector::detect(const RgbdFrame& frame) const {
  const int w = frame.intrinsics.width, h = frame.intrinsics.height;
  if (w <= 0 || h <= 0) throw Error("detect: the frame has no pixels");
  const std::size_t n_px = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (frame.rgb.size() != 3 * n_px) {
    throw Error("detect: colour image has " + std::to_string(frame.rgb.size()) +
                " bytes, expected " + std::to_string(3 * n_px) + " for " + std::to_string(w) +
                " x " + std::to_string(h));
  }
  if (!frame.depth_m.empty() && frame.depth_m.size() != n_px) {
    throw Error("detect: depth image has " + std::to_string(frame.depth_m.size()) +
                " pixels, expected " + std::to_string(n_px));
  }

  // OpenCV only reads the buffer here.
  const cv::Mat rgb(h, w, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
  Workspace& ws = workspace();
  cv::Mat& hsv = ws.hsv;
  // With an opening of side >= 2 the HSV image is needed only near in-range even pixels: those are
  // found first on the even pixels, then the full-resolution HSV is computed in their boxes.
  const int kernel = options_.opening_kernel_px;
  const bool boxed = kernel >= 2;
  cv::Rect target_box, person_box;
  if (boxed) {
    const int we = (w + 1) / 2, he = (h + 1) / 2;
    ws.rgb_even.create(he, we, CV_8UC3);
    for (int v = 0; v < he; ++v) {
      const std::uint8_t* src = frame.rgb.data() + 3 * frame.pixel(0, 2 * v);
      std::uint8_t* dst = ws.rgb_even.ptr<std::uint8_t>(v);
      for (int u = 0; u < we; ++u) {
        dst[3 * u] = src[6 * u];
        dst[3 * u + 1] = src[6 * u + 1];
        dst[3 * u + 2] = src[6 * u + 2];
      }
    }
    cv::cvtColor(ws.rgb_even, ws.hsv_even, cv::COLOR_RGB2HSV);
    const std::array<cv::Rect, 2> boxes =
        candidate_boxes(ws.hsv_even, {&options_.target, &options_.person}, kernel, w, h);
    target_box = boxes[0];
    person_box = boxes[1];
    hsv.create(h, w, CV_8UC3);
    for (const cv::Rect& box : {target_box, person_box}) {
      if (box.empty()) continue;
      cv::Mat hsv_box = hsv(box);
      cv::cvtColor(rgb(box), hsv_box, cv::COLOR_RGB2HSV);
    }
  } else {
    cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV);
  }

  std::vector<Detection> out;
  // Targets: the centroid pixel at the median depth of the region (robust to rim pixels).
  for (Region& r : regions_of(hsv, options_.target, kernel, options_.target_min_area_px, frame,
                              false, options_.keep_region_pixels, boxed ? &target_box : nullptr)) {
    std::optional<Eigen::Vector3d> world;
    if (!r.depths.empty()) {
      auto mid = r.depths.begin() + static_cast<std::ptrdiff_t>(r.depths.size() / 2);
      std::nth_element(r.depths.begin(), mid, r.depths.end());
      const double z = *mid;
      world = frame.world_T_camera *
              frame.intrinsics.back_project(r.centroid_px.x(), r.centroid_px.y(), z);
    }
    Detection d = to_detection(std::move(r), DetectionKind::kTarget, options_.target_min_area_px,
                               options_.keep_region_pixels);
    d.world_point = world;
    out.push_back(std::move(d));
  }

  // Person: regions in clothing colour; pieces whose mean points are close are one person. Merged
  // largest first, so the result does not depend on where a piece lies in the image.
  std::vector<Region> pieces =
      regions_of(hsv, options_.person, kernel, options_.person_min_area_px, frame, true,
                 options_.keep_region_pixels, boxed ? &person_box : nullptr);
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const Region& a, const Region& b) { return a.pixel_count > b.pixel_count; });
  std::vector<Region> people;
  const double merge2 = options_.person_merge_distance_m * options_.person_merge_distance_m;
  for (Region& piece : pieces) {
    Region* into = nullptr;
    if (piece.valid > 0) {
      const Eigen::Vector2d p = (piece.world_sum / piece.valid).head<2>();
      for (Region& person : people) {
        if (person.valid == 0) continue;
        const Eigen::Vector2d q = (person.world_sum / person.valid).head<2>();
        if ((p - q).squaredNorm() <= merge2) {
          into = &person;
          break;
        }
      }
    }
    if (into == nullptr) {
      people.push_back(std::move(piece));
      continue;
    }
    const double total = into->pixel_count + piece.pixel_count;
    into->centroid_px =
        (into->centroid_px * into->pixel_count + piece.centroid_px * piece.pixel_count) / total;
    into->bbox.u_min = std::min(into->bbox.u_min, piece.bbox.u_min);
    into->bbox.v_min = std::min(into->bbox.v_min, piece.bbox.v_min);
    into->bbox.u_max = std::max(into->bbox.u_max, piece.bbox.u_max);
    into->bbox.v_max = std::max(into->bbox.v_max, piece.bbox.v_max);
    into->pixel_count += piece.pixel_count;
    into->valid += piece.valid;
    into->world_sum += piece.world_sum;
    into->pixels.insert(into->pixels.end(), piece.pixels.begin(), piece.pixels.end());
  }
  const Eigen::Vector2d camera_xy = frame.world_T_camera.translation().head<2>();
  for (Region& r : people) {
    std::optional<Eigen::Vector3d> world;
    if (r.valid > 0) {
      Eigen::Vector2d xy = (r.world_sum / r.valid).head<2>();
      const Eigen::Vector2d away = xy - camera_xy;
      constexpr double kQuarterPi = 0.78539816339744830962;
      if (away.norm() > 1e-9) xy += kQuarterPi * options_.person_body_radius_m * away.normalized();
      world = Eigen::Vector3d(xy.x(), xy.y(), 0.0);
    }
    if (options_.keep_region_pixels) std::sort(r.pixels.begin(), r.pixels.end());
    Detection d = to_detection(std::move(r), DetectionKind::kPerson, options_.person_min_area_px,
                               options_.keep_region_pixels);
    d.world_point = world;
    out.push_back(std::move(d));
  }

  // Simulated misses: one uniform draw per detection, in output order, from a stream keyed by the
  // frame's timestamp (microseconds).
  if (options_.target_miss_probability > 0.0 || options_.person_miss_probability > 0.0) {
    const double t_us = frame.timestamp_s * 1e6;
    const auto key = std::isfinite(t_us) && std::abs(t_us) < 9.0e18
                         ? static_cast<std::uint64_t>(std::llround(t_us))
                         : std::uint64_t{0};
    coseek::Rng rng(coseek::derive_seed(options_.miss_seed, "detector-miss", key));
    std::vector<Detection> kept;
    kept.reserve(out.size());
    for (Detection& d : out) {
      const double p = d.kind == DetectionKind::kTarget ? options_.target_miss_probability
                                                        : options_.person_miss_probability;
      if (coseek::uniform01(rng) >= p) kept.push_back(std::move(d));
    }
    out = std::move(kept);
  }
  return out;
}

namespace {

// Squared distance from p to segment ab.
double segment_distance2(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

}  // namespace

std::optional<int> assign_to_desk(const Eigen::Vector3d& world_point,
                                  const std::vector<DeskSurface>& desks,
                                  const DeskAssignmentOptions& options) {
  if (!world_point.allFinite()) return std::nullopt;
  const Eigen::Vector2d p = world_point.head<2>();
  std::optional<int> best;
  double best_outside = std::numeric_limits<double>::infinity();
  double best_dz = std::numeric_limits<double>::infinity();
  for (const DeskSurface& desk : desks) {
    if (desk.polygon.size() < 3) continue;
    const double dz = std::abs(world_point.z() - (desk.top_height_m + options.target_radius_m));
    if (dz > options.height_tolerance_m) continue;
    double outside = 0.0;  // distance outside the polygon, 0 inside
    if (!geometry::point_in_polygon(desk.polygon, p)) {
      double d2 = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0, j = desk.polygon.size() - 1; i < desk.polygon.size(); j = i++) {
        d2 = std::min(d2, segment_distance2(p, desk.polygon[j], desk.polygon[i]));
      }
      outside = std::sqrt(d2);
      if (outside > options.margin_m) continue;
    }
    if (outside < best_outside || (outside == best_outside && dz < best_dz)) {
      best = desk.id;
      best_outside = outside;
      best_dz = dz;
    }
  }
  return best;
}

}  // namespace coseek::perception
