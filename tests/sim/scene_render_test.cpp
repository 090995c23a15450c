// The top-down picture: geometry of the image and the colours at known world points.
#include <gtest/gtest.h>

#include <cmath>

#include "coseek/core/error.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_render.hpp"

namespace coseek::sim {
namespace {

Rgb scaled(const Rgb& c, double f) {
  return {static_cast<std::uint8_t>(std::lround(c[0] * f)),
          static_cast<std::uint8_t>(std::lround(c[1] * f)),
          static_cast<std::uint8_t>(std::lround(c[2] * f))};
}

Rgb at_world(const TopDownImage& img, const Eigen::Vector2d& p) {
  const Eigen::Vector2i px = img.pixel_of(p);
  return img.at(px.x(), px.y());
}

class OfficePicture : public ::testing::Test {
 protected:
  void SetUp() override {
    office_ = load_scene(resolve_scene("office"));
    targets_ = place_targets(office_, 4);
    image_ = render_top_down(office_, targets_);
  }
  Scene office_;
  std::vector<Target> targets_;
  TopDownImage image_;
};

TEST_F(OfficePicture, SizeFollowsBoundsAndScale) {
  const Eigen::Vector2d extent = office_.max_corner() - office_.min_corner();
  EXPECT_EQ(image_.width, static_cast<int>(std::ceil(extent.x() * 50)) + 80);
  EXPECT_EQ(image_.height, static_cast<int>(std::ceil(extent.y() * 50)) + 80 + 34);
  EXPECT_EQ(image_.rgb.size(), 3u * image_.width * image_.height);
  // The scene's lower-left corner lands margin pixels in from the left and bottom.
  const Eigen::Vector2i lo = image_.pixel_of(office_.min_corner());
  EXPECT_EQ(lo.x(), 40);
  EXPECT_EQ(lo.y(), image_.height - 40);
  TopDownOptions big;
  big.pixels_per_m = 100;
  const TopDownImage twice = render_top_down(office_, {}, big);
  EXPECT_NEAR(twice.width - 80, 2 * (image_.width - 80), 1);
}

TEST_F(OfficePicture, ColoursAtKnownPlaces) {
  // Outside the scene: white background.
  EXPECT_EQ(image_.at(2, 2), (Rgb{255, 255, 255}));
  // Free floor between grid lines.
  EXPECT_EQ(at_world(image_, {12.5, 8.5}), office_.floor_color);
  // The middle of the south wall: the wall colour darkened to 45 %.
  EXPECT_EQ(at_world(image_, {7.3, 0.0}), scaled(office_.walls[0].color, 0.45));
  // Desk 1 away from its id label.
  const Desk* d1 = office_.find_desk(1);
  ASSERT_NE(d1, nullptr);
  EXPECT_EQ(at_world(image_, d1->center + Eigen::Vector2d(0.45, 0.2)), d1->color);
  // A shelf near one end (its label sits in the middle).
  const Box& shelf = office_.boxes[0];
  EXPECT_EQ(at_world(image_, shelf.center - Eigen::Vector2d(0.8, 0.0)), shelf.color);
  // Each target is a dot in the target colour.
  for (const Target& t : targets_) {
    EXPECT_EQ(at_world(image_, t.center.head<2>()), office_.targets.color);
  }
  // The robot's disc beside its heading arrow and letter: blue. The person's: green.
  const auto side = [](const geometry::Pose2& p) -> Eigen::Vector2d {
    return p.position() +
           0.18 * Eigen::Vector2d(std::cos(p.yaw + 1.5708), std::sin(p.yaw + 1.5708));
  };
  EXPECT_EQ(at_world(image_, side(office_.robot_start)), (Rgb{30, 90, 200}));
  EXPECT_EQ(at_world(image_, side(office_.person_start)), (Rgb{20, 160, 60}));
}

TEST_F(OfficePicture, DeskIdsAreWritten) {
  TopDownOptions no_ids;
  no_ids.draw_desk_ids = false;
  const TopDownImage plain = render_top_down(office_, targets_, no_ids);
  for (const Desk& d : office_.desks) {
    // Around the desk centre the plain picture is all desk colour; the labelled one is not.
    int differing = 0;
    const Eigen::Vector2i c = image_.pixel_of(d.center);
    for (int dy = -4; dy <= 4; ++dy) {
      for (int dx = -8; dx <= 8; ++dx) {
        EXPECT_EQ(plain.at(c.x() + dx, c.y() + dy), d.color);
        differing += image_.at(c.x() + dx, c.y() + dy) != d.color;
      }
    }
    EXPECT_GT(differing, 5) << "desk " << d.id;
  }
}

TEST_F(OfficePicture, PngIsDeterministic) {
  const std::string a = render_top_down_png(office_, targets_);
  EXPECT_EQ(a.substr(1, 3), "PNG");
  EXPECT_EQ(render_top_down_png(office_, targets_), a);
  EXPECT_EQ(encode_png(image_), a);
  EXPECT_NE(render_top_down_png(office_, place_targets(office_, 5)), a);
}

TEST(ScenePicture, RejectsBadScale) {
  const Scene office = load_scene(resolve_scene("office"));
  TopDownOptions o;
  o.pixels_per_m = 0;
  EXPECT_THROW((void)render_top_down(office, {}, o), Error);
  TopDownImage broken;
  broken.width = 3;
  broken.height = 3;
  EXPECT_THROW((void)encode_png(broken), Error);
}

}  // namespace
}  // namespace coseek::sim
