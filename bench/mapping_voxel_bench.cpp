// Frame integration into the voxel map against OcTree::insertPointCloud (plain and discretize),
// and the height slice update, on one 640x480 frame of the analytic box office.

#include <benchmark/benchmark.h>

#include "../tests/mapping/voxel_synthetic.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"

namespace {

struct BenchFrame {
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3d origin;
  octomap::Pointcloud octomap_points;
};

const BenchFrame& frame() {
  static const BenchFrame f = [] {
    BenchFrame b;
    const auto k = coseek::perception::CameraIntrinsics::xtion();
    const auto pose = coseek::test::look({1.0, 2.5, 1.0}, -0.6, -0.45);
    const auto rgbd = coseek::test::render_boxes(coseek::test::synthetic_office(), k, pose, 0.004);
    b.points = coseek::perception::depth_to_world_cloud(rgbd).points;
    b.origin = pose.translation();
    for (const auto& p : b.points) b.octomap_points.push_back(p.x(), p.y(), p.z());
    return b;
  }();
  return f;
}

void BM_VoxelMapIntegrate(benchmark::State& state) {
  const BenchFrame& f = frame();
  for (auto _ : state) {
    state.PauseTiming();
    coseek::mapping::VoxelMap map;
    state.ResumeTiming();
    benchmark::DoNotOptimize(map.integrate(f.points, f.origin));
  }
}
BENCHMARK(BM_VoxelMapIntegrate)->Unit(benchmark::kMillisecond);

void insert(benchmark::State& state, bool discretize) {
  const BenchFrame& f = frame();
  const octomap::point3d o(static_cast<float>(f.origin.x()), static_cast<float>(f.origin.y()),
                           static_cast<float>(f.origin.z()));
  for (auto _ : state) {
    state.PauseTiming();
    octomap::OcTree tree(0.05);
    state.ResumeTiming();
    tree.insertPointCloud(f.octomap_points, o, 3.5, false, discretize);
    benchmark::DoNotOptimize(tree.size());
  }
}
void BM_InsertPointCloudPlain(benchmark::State& state) { insert(state, false); }
void BM_InsertPointCloudDiscretize(benchmark::State& state) { insert(state, true); }
BENCHMARK(BM_InsertPointCloudPlain)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_InsertPointCloudDiscretize)->Unit(benchmark::kMillisecond);

void BM_HeightSliceUpdate(benchmark::State& state) {
  const BenchFrame& f = frame();
  coseek::mapping::VoxelMap map;
  map.integrate(f.points, f.origin);
  const auto changes = map.last_changes();
  const auto grid = coseek::geometry::Grid2::covering(Eigen::Vector2d(-0.2, -0.2),
                                                      Eigen::Vector2d(6.2, 5.2), 0.05);
  for (auto _ : state) {
    state.PauseTiming();
    coseek::mapping::HeightSlice slice(grid, 0.05);
    state.ResumeTiming();
    benchmark::DoNotOptimize(slice.update(changes));
  }
}
BENCHMARK(BM_HeightSliceUpdate)->Unit(benchmark::kMillisecond);

}  // namespace
