#include "coseek/sim/scene_render.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::sim {
namespace {

cv::Scalar bgr(const Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); }
// Black or white, whichever reads better on `c`.
cv::Scalar text_on(const Rgb& c) {
  const double luma = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
  return luma > 150 ? cv::Scalar(30, 30, 30) : cv::Scalar(255, 255, 255);
}
cv::Scalar darker(const Rgb& c, double f = 0.6) { return cv::Scalar(c[2] * f, c[1] * f, c[0] * f); }

// World (m) to pixel coordinates; y flipped so that +y is up.
struct View {
  Eigen::Vector2d lo;
  double ppm = 50.0;
  int margin = 40;
  int top = 34;
  int height_px = 0;

  [[nodiscard]] cv::Point2d px(const Eigen::Vector2d& p) const {
    return {margin + (p.x() - lo.x()) * ppm, height_px - margin - (p.y() - lo.y()) * ppm};
  }
  [[nodiscard]] cv::Point ipx(const Eigen::Vector2d& p) const {
    const cv::Point2d q = px(p);
    return {static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y))};
  }
};

std::vector<cv::Point> polygon(const View& v, const Eigen::Vector2d& center, double sx, double sy,
                               double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector2d ax(c * sx / 2, s * sx / 2), ay(-s * sy / 2, c * sy / 2);
  return {v.ipx(center - ax - ay), v.ipx(center + ax - ay), v.ipx(center + ax + ay),
          v.ipx(center - ax + ay)};
}

void fill_rect(cv::Mat& img, const View& v, const Eigen::Vector2d& center, double sx, double sy,
               double yaw, const cv::Scalar& fill, const cv::Scalar& edge) {
  const std::vector<cv::Point> poly = polygon(v, center, sx, sy, yaw);
  cv::fillConvexPoly(img, poly, fill, cv::LINE_AA);
  cv::polylines(img, poly, true, edge, 1, cv::LINE_AA);
}

void centered_text(cv::Mat& img, const std::string& text, const cv::Point2d& at, double scale,
                   const cv::Scalar& color, int thickness = 1) {
  int baseline = 0;
  const cv::Size sz = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
  cv::putText(
      img, text,
      cv::Point(static_cast<int>(at.x - sz.width / 2.0), static_cast<int>(at.y + sz.height / 2.0)),
      cv::FONT_HERSHEY_SIMPLEX, scale, color, thickness, cv::LINE_AA);
}

void agent(cv::Mat& img, const View& v, const geometry::Pose2& pose, double radius_m,
           const cv::Scalar& color, const std::string& letter) {
  const cv::Point c = v.ipx(pose.position());
  const int r = std::max(3, static_cast<int>(std::lround(radius_m * v.ppm)));
  cv::circle(img, c, r, color, cv::FILLED, cv::LINE_AA);
  cv::circle(img, c, r, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  const Eigen::Vector2d tip =
      pose.position() + (radius_m + 0.35) * Eigen::Vector2d(std::cos(pose.yaw), std::sin(pose.yaw));
  cv::arrowedLine(img, c, v.ipx(tip), cv::Scalar(20, 20, 20), 2, cv::LINE_AA, 0, 0.35);
  centered_text(img, letter, c, 0.4 * v.ppm / 50.0, cv::Scalar(255, 255, 255), 1);
}

}  // namespace

Eigen::Vector2i TopDownImage::pixel_of(const Eigen::Vector2d& p) const {
  return {
      static_cast<int>(std::lround(margin_px + (p.x() - world_min.x()) * pixels_per_m)),
      static_cast<int>(std::lround(height - margin_px - (p.y() - world_min.y()) * pixels_per_m))};
}

Rgb TopDownImage::at(int column, int row) const {
  if (column < 0 || row < 0 || column >= width || row >= height) {
    throw Error("top-down picture: pixel outside the image");
  }
  const std::size_t i = 3 * (static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                             static_cast<std::size_t>(column));
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

TopDownImage render_top_down(const Scene& scene, const std::vector<Target>& targets,
                             const TopDownOptions& options) {
  if (options.pixels_per_m <= 0 || options.pixels_per_m > 1000) {
    throw Error("top-down picture: pixels_per_m must be in (0, 1000]");
  }
  View v;
  v.lo = scene.min_corner();
  const Eigen::Vector2d hi = scene.max_corner();
  v.ppm = options.pixels_per_m;
  v.margin = options.margin_px;
  v.top = options.title_height_px;
  const int w = static_cast<int>(std::ceil((hi.x() - v.lo.x()) * v.ppm)) + 2 * v.margin;
  const int h = static_cast<int>(std::ceil((hi.y() - v.lo.y()) * v.ppm)) + 2 * v.margin + v.top;
  v.height_px = h;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));

  // Floor under the walls' bounding box, with a 1 m grid.
  cv::rectangle(img, v.ipx(v.lo), v.ipx(hi), bgr(scene.floor_color), cv::FILLED);
  const cv::Scalar grid_color = darker(scene.floor_color, 0.93);
  for (double x = std::ceil(v.lo.x()); x <= hi.x(); x += 1.0) {
    cv::line(img, v.ipx({x, v.lo.y()}), v.ipx({x, hi.y()}), grid_color, 1);
  }
  for (double y = std::ceil(v.lo.y()); y <= hi.y(); y += 1.0) {
    cv::line(img, v.ipx({v.lo.x(), y}), v.ipx({hi.x(), y}), grid_color, 1);
  }

  const ScenePrimitives prims = build_primitives(scene, {});
  for (const BoxPrimitive& b : prims.boxes) {
    if (label_kind(b.label) != ElementKind::kWall) continue;
    fill_rect(img, v, b.center.head<2>(), 2 * b.half_extents.x(), 2 * b.half_extents.y(), b.yaw_rad,
              darker(b.color, 0.45), darker(b.color, 0.3));
  }
  const double text_scale = 0.38 * v.ppm / 50.0;
  for (const Box& b : scene.boxes) {
    fill_rect(img, v, b.center, b.size_m.x(), b.size_m.y(), b.yaw_rad, bgr(b.color),
              darker(b.color, 0.5));
    // The kind, where it fits inside the box's picture.
    const std::vector<cv::Point> poly = polygon(v, b.center, b.size_m.x(), b.size_m.y(), b.yaw_rad);
    const cv::Rect bounds = cv::boundingRect(poly);
    int baseline = 0;
    const cv::Size text =
        cv::getTextSize(b.kind, cv::FONT_HERSHEY_SIMPLEX, 0.8 * text_scale, 1, &baseline);
    if (text.width + 4 <= bounds.width && text.height + 4 <= bounds.height) {
      centered_text(img, b.kind, v.px(b.center), 0.8 * text_scale, text_on(b.color));
    }
  }
  // Chairs: seat and backrest (same shapes as the primitives).
  for (const Chair& ch : scene.chairs) {
    const double c = std::cos(ch.yaw_rad), s = std::sin(ch.yaw_rad);
    const Eigen::Vector2d back = ch.center + Eigen::Vector2d(c * -0.21, s * -0.21);
    fill_rect(img, v, ch.center, 0.45, 0.45, ch.yaw_rad, bgr(ch.color), cv::Scalar(90, 90, 90));
    fill_rect(img, v, back, 0.06, 0.45, ch.yaw_rad, darker(ch.color, 0.5), cv::Scalar(90, 90, 90));
  }
  for (const Desk& d : scene.desks) {
    fill_rect(img, v, d.center, d.size_m.x(), d.size_m.y(), d.yaw_rad, bgr(d.color),
              darker(d.color, 0.5));
    if (options.draw_desk_ids) {
      centered_text(img, std::to_string(d.id), v.px(d.center), text_scale * 1.2, text_on(d.color),
                    1);
    }
  }
  for (const Target& t : targets) {
    const int r = std::max(4, static_cast<int>(std::lround(t.radius_m * v.ppm)));
    cv::circle(img, v.ipx(t.center.head<2>()), r, bgr(scene.targets.color), cv::FILLED,
               cv::LINE_AA);
    cv::circle(img, v.ipx(t.center.head<2>()), r, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  agent(img, v, scene.person_start, 0.25, cv::Scalar(60, 160, 20), "P");
  agent(img, v, scene.robot_start, 0.25, cv::Scalar(200, 90, 30), "R");

  // Title and scale bar.
  cv::putText(img, scene.name, cv::Point(v.margin, v.top - 6), cv::FONT_HERSHEY_SIMPLEX, 0.7,
              cv::Scalar(20, 20, 20), 2, cv::LINE_AA);
  const double bar_m = (hi.x() - v.lo.x()) > 12 ? 2.0 : 1.0;
  const cv::Point b0(v.margin, h - v.margin / 2);
  const cv::Point b1(v.margin + static_cast<int>(std::lround(bar_m * v.ppm)), h - v.margin / 2);
  cv::line(img, b0, b1, cv::Scalar(0, 0, 0), 3);
  cv::line(img, b0 + cv::Point(0, -5), b0 + cv::Point(0, 5), cv::Scalar(0, 0, 0), 2);
  cv::line(img, b1 + cv::Point(0, -5), b1 + cv::Point(0, 5), cv::Scalar(0, 0, 0), 2);
  char label[16];
  std::snprintf(label, sizeof label, "%g m", bar_m);
  cv::putText(img, label, b1 + cv::Point(8, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);

  TopDownImage out;
  out.width = w;
  out.height = h;
  out.world_min = v.lo;
  out.pixels_per_m = v.ppm;
  out.margin_px = v.margin;
  cv::Mat rgb_img;
  cv::cvtColor(img, rgb_img, cv::COLOR_BGR2RGB);
  out.rgb.assign(rgb_img.data, rgb_img.data + rgb_img.total() * 3);
  return out;
}

std::string encode_png(const TopDownImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() !=
          3 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
    throw Error("top-down picture: image size does not match its pixels");
  }
  const cv::Mat rgb(image.height, image.width, CV_8UC3,
                    const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr_img;
  cv::cvtColor(rgb, bgr_img, cv::COLOR_RGB2BGR);
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", bgr_img, bytes)) throw std::runtime_error("PNG encoding failed");
  return std::string(bytes.begin(), bytes.end());
}

std::string render_top_down_png(const Scene& scene, const std::vector<Target>& targets,
                                const TopDownOptions& options) {
  return encode_png(render_top_down(scene, targets, options));
}

void write_top_down_png(const std::filesystem::path& path, const Scene& scene,
                        const std::vector<Target>& targets, const TopDownOptions& options) {
  write_bytes_atomically(path, render_top_down_png(scene, targets, options));
}

}  // namespace coseek::sim
