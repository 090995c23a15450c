// Ray-cast RGB-D camera and planar laser over the scene primitives with Embree 3.
//
// Geometry: boxes become one triangle mesh (12 triangles each); spheres and vertical cylinders are
// one Embree user geometry with exact analytic intersection; the person is a second user geometry
// that set_person() updates and enables or disables. Each call is single-threaded and uses no
// mutable state besides the Embree scene, so one Renderer can be used const from one thread while
// other renderers run on other threads.
//
// Camera rays are traced in coherent 4x4 pixel packets (rtcIntersect16). A ray through pixel
// (u, v) has the world direction R ((u - cx) / fx, (v - cy) / fy, 1), so Embree's hit distance t
// is the depth along the optical axis directly.

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "coseek/sim/sensors.hpp"
#include "render_noise.hpp"

namespace coseek::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Rays of the camera end here: far beyond any indoor scene, short enough for float precision.
constexpr float kCameraFarM = 1000.0f;
// Geometry id of the person in its own scene (distinct from every static geometry id).
constexpr unsigned kPersonGeomId = 8;
// Surface table slots: geometry ids below this, then the background (RTC_INVALID_GEOMETRY_ID).
constexpr unsigned kBackgroundSlot = 9;

// Shading: ambient plus Lambertian against one fixed light (world frame, pointing towards the
// light: from above, slightly oblique so that wall orientations differ), with a slight falloff.
constexpr float kAmbient = 0.35f;
constexpr float kDiffuse = 0.65f;
constexpr float kFalloffPerM = 0.04f;
const Eigen::Vector3f kLightDir = Eigen::Vector3f(0.35f, 0.25f, 0.9f).normalized();

// Colour and label of one Embree primitive. Flat faces (box triangles, seen from outside) have
// a constant normal, so their shaded colour is computed once.
struct Surface {
  std::array<float, 3> albedo{0.0f, 0.0f, 0.0f};
  std::array<float, 3> shaded{0.0f, 0.0f, 0.0f};  // albedo * (ambient + diffuse * lambert)
  bool flat = false;
  Label label = 0;
};

[[nodiscard]] float lambert_shade(const Eigen::Vector3f& unit_normal) {
  return kAmbient + kDiffuse * std::max(0.0f, unit_normal.dot(kLightDir));
}

// One analytic primitive of a user geometry: a sphere or a vertical cylinder with caps.
struct Analytic {
  enum class Kind { kSphere, kCylinder } kind = Kind::kSphere;
  double cx = 0.0, cy = 0.0, cz = 0.0;  // sphere centre; cylinder axis at (cx, cy)
  double radius = 0.0;
  double z_min = 0.0, z_max = 0.0;  // cylinder only
};

// Nearest intersection of the ray with `a` in [tnear, tfar]; returns false if none. `n` gets the
// outward (unnormalised) normal.
bool intersect_analytic(const Analytic& a, double ox, double oy, double oz, double dx, double dy,
                        double dz, double tnear, double tfar, double& t_hit, double n[3]) {
  bool found = false;
  double best = tfar;
  auto consider = [&](double t, double nx, double ny, double nz) {
    if (t >= tnear && t <= best) {
      best = t;
      n[0] = nx;
      n[1] = ny;
      n[2] = nz;
      found = true;
    }
  };
  if (a.kind == Analytic::Kind::kSphere) {
    const double px = ox - a.cx, py = oy - a.cy, pz = oz - a.cz;
    const double qa = dx * dx + dy * dy + dz * dz;
    const double qb = px * dx + py * dy + pz * dz;
    const double qc = px * px + py * py + pz * pz - a.radius * a.radius;
    const double disc = qb * qb - qa * qc;
    if (disc < 0.0 || qa <= 0.0) return false;
    const double s = std::sqrt(disc);
    for (const double t : {(-qb - s) / qa, (-qb + s) / qa}) {
      consider(t, px + t * dx, py + t * dy, pz + t * dz);
    }
  } else {
    const double px = ox - a.cx, py = oy - a.cy;
    const double qa = dx * dx + dy * dy;
    if (qa > 0.0) {
      const double qb = px * dx + py * dy;
      const double qc = px * px + py * py - a.radius * a.radius;
      const double disc = qb * qb - qa * qc;
      if (disc >= 0.0) {
        const double s = std::sqrt(disc);
        for (const double t : {(-qb - s) / qa, (-qb + s) / qa}) {
          const double z = oz + t * dz;
          if (z >= a.z_min && z <= a.z_max) consider(t, px + t * dx, py + t * dy, 0.0);
        }
      }
    }
    if (dz != 0.0) {
      const double r2 = a.radius * a.radius;
      for (const double zc : {a.z_min, a.z_max}) {
        const double t = (zc - oz) / dz;
        const double x = px + t * dx, y = py + t * dy;
        if (x * x + y * y <= r2) consider(t, 0.0, 0.0, zc == a.z_max ? 1.0 : -1.0);
      }
    }
  }
  if (found) t_hit = best;
  return found;
}

void analytic_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* prims = static_cast<const Analytic*>(args->geometryUserPtr);
  const Analytic& a = prims[args->primID];
  RTCBounds* b = args->bounds_o;
  const double zlo = a.kind == Analytic::Kind::kSphere ? a.cz - a.radius : a.z_min;
  const double zhi = a.kind == Analytic::Kind::kSphere ? a.cz + a.radius : a.z_max;
  // Pad by a float ulp-scale margin so that the float box encloses the double surface.
  constexpr double kPad = 1e-4;
  b->lower_x = static_cast<float>(a.cx - a.radius - kPad);
  b->lower_y = static_cast<float>(a.cy - a.radius - kPad);
  b->lower_z = static_cast<float>(zlo - kPad);
  b->upper_x = static_cast<float>(a.cx + a.radius + kPad);
  b->upper_y = static_cast<float>(a.cy + a.radius + kPad);
  b->upper_z = static_cast<float>(zhi + kPad);
}

void analytic_intersect(const RTCIntersectFunctionNArguments* args) {
  const auto* prims = static_cast<const Analytic*>(args->geometryUserPtr);
  const Analytic& a = prims[args->primID];
  const unsigned n_rays = args->N;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n_rays);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n_rays);
  for (unsigned i = 0; i < n_rays; ++i) {
    if (args->valid[i] != -1) continue;
    double t = 0.0, nrm[3];
    if (!intersect_analytic(a, RTCRayN_org_x(ray, n_rays, i), RTCRayN_org_y(ray, n_rays, i),
                            RTCRayN_org_z(ray, n_rays, i), RTCRayN_dir_x(ray, n_rays, i),
                            RTCRayN_dir_y(ray, n_rays, i), RTCRayN_dir_z(ray, n_rays, i),
                            RTCRayN_tnear(ray, n_rays, i), RTCRayN_tfar(ray, n_rays, i), t, nrm)) {
      continue;
    }
    RTCRayN_tfar(ray, n_rays, i) = static_cast<float>(t);
    RTCHitN_Ng_x(hit, n_rays, i) = static_cast<float>(nrm[0]);
    RTCHitN_Ng_y(hit, n_rays, i) = static_cast<float>(nrm[1]);
    RTCHitN_Ng_z(hit, n_rays, i) = static_cast<float>(nrm[2]);
    RTCHitN_u(hit, n_rays, i) = 0.0f;
    RTCHitN_v(hit, n_rays, i) = 0.0f;
    RTCHitN_primID(hit, n_rays, i) = args->primID;
    RTCHitN_geomID(hit, n_rays, i) = args->geomID;
    RTCHitN_instID(hit, n_rays, i, 0) = args->context->instID[0];
  }
}

void analytic_occluded(const RTCOccludedFunctionNArguments* args) {
  const auto* prims = static_cast<const Analytic*>(args->geometryUserPtr);
  const Analytic& a = prims[args->primID];
  const unsigned n_rays = args->N;
  RTCRayN* ray = args->ray;
  for (unsigned i = 0; i < n_rays; ++i) {
    if (args->valid[i] != -1) continue;
    double t = 0.0, nrm[3];
    if (intersect_analytic(a, RTCRayN_org_x(ray, n_rays, i), RTCRayN_org_y(ray, n_rays, i),
                           RTCRayN_org_z(ray, n_rays, i), RTCRayN_dir_x(ray, n_rays, i),
                           RTCRayN_dir_y(ray, n_rays, i), RTCRayN_dir_z(ray, n_rays, i),
                           RTCRayN_tnear(ray, n_rays, i), RTCRayN_tfar(ray, n_rays, i), t, nrm)) {
      RTCRayN_tfar(ray, n_rays, i) = -kInf;
    }
  }
}

[[noreturn]] void throw_embree(RTCDevice device, const std::string& what) {
  const RTCError code = rtcGetDeviceError(device);
  throw std::runtime_error("Embree: " + what + " failed (error " +
                           std::to_string(static_cast<int>(code)) + ")");
}

Surface surface_of(const Rgb& color, Label label) {
  Surface s;
  for (int c = 0; c < 3; ++c) s.albedo[c] = static_cast<float>(color[c]);
  s.label = label;
  return s;
}

}  // namespace

Eigen::Isometry3d camera_pose(const geometry::Pose2& base, double pan_rad, double tilt_rad,
                              const HeadOptions& head) {
  // The head cannot turn beyond its limits: clamp like the real pan/tilt unit.
  const double pan = std::clamp(pan_rad, -head.max_pan_rad, head.max_pan_rad);
  const double tilt = std::clamp(tilt_rad, head.min_tilt_rad, head.max_tilt_rad);
  // Head frame: x forward, y left, z up; pan about +z, then tilt (positive raises x towards +z).
  const Eigen::Matrix3d world_R_head =
      (Eigen::AngleAxisd(base.yaw + pan, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  // Optical axes in the head frame: z = forward, x = right (-y), y = down (-z).
  Eigen::Matrix3d head_R_optical;
  head_R_optical.col(0) = -Eigen::Vector3d::UnitY();
  head_R_optical.col(1) = -Eigen::Vector3d::UnitZ();
  head_R_optical.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  world_T_camera.linear() = world_R_head * head_R_optical;
  const Eigen::Vector2d mount = base.transform({head.forward_offset_m, 0.0});
  world_T_camera.translation() = Eigen::Vector3d(mount.x(), mount.y(), head.mount_height_m);
  return world_T_camera;
}

struct Renderer::Impl {
  CameraOptions camera;
  LaserOptions laser;
  RTCDevice device = nullptr;
  // The static geometry is built once (high quality); the person lives in a scene of its own
  // (rebuilt in microseconds by set_person) that camera rays visit only near its projection.
  RTCScene static_scene = nullptr;
  RTCScene person_scene = nullptr;
  // Static surfaces; static geometry g's primitive p is surfaces[surface_offset[g] + p].
  std::vector<Surface> surfaces;
  std::vector<std::size_t> surface_offset;
  std::array<Surface, 2> person_surfaces;
  std::vector<Analytic> static_analytic;  // spheres and cylinders of the static scene
  std::vector<Analytic> person_analytic;  // body cylinder and head sphere
  RTCGeometry person_geometry = nullptr;
  bool person_enabled = false;
  const detail::QuantileNormal* normal = nullptr;

  ~Impl() {
    if (person_scene) rtcReleaseScene(person_scene);
    if (static_scene) rtcReleaseScene(static_scene);
    if (device) rtcReleaseDevice(device);
  }

  unsigned attach(RTCGeometry geometry, const std::vector<Surface>& geometry_surfaces) {
    const unsigned id = rtcAttachGeometry(static_scene, geometry);
    rtcReleaseGeometry(geometry);
    if (surface_offset.size() <= id) surface_offset.resize(id + 1, 0);
    surface_offset[id] = surfaces.size();
    surfaces.insert(surfaces.end(), geometry_surfaces.begin(), geometry_surfaces.end());
    return id;
  }

  // First surface of each geometry id (static ones, the person), and a black background with
  // label 0 for rays that hit nothing (slot kBackgroundSlot); filled once after building.
  std::array<const Surface*, kBackgroundSlot + 1> surface_base{};
  Surface background;

  void fill_surface_base() {
    background.flat = true;
    surface_base.fill(&background);
    for (std::size_t g = 0; g < surface_offset.size() && g < kBackgroundSlot; ++g) {
      surface_base[g] = surfaces.data() + surface_offset[g];
    }
    surface_base[kPersonGeomId] = person_surfaces.data();
  }

  RTCGeometry new_analytic_geometry(std::vector<Analytic>& prims) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    if (!g) throw_embree(device, "rtcNewGeometry(user)");
    rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(prims.size()));
    rtcSetGeometryUserData(g, prims.data());
    rtcSetGeometryBoundsFunction(g, analytic_bounds, nullptr);
    rtcSetGeometryIntersectFunction(g, analytic_intersect);
    rtcSetGeometryOccludedFunction(g, analytic_occluded);
    return g;
  }

  void add_boxes(const std::vector<BoxPrimitive>& boxes) {
    if (boxes.empty()) return;
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) throw_embree(device, "rtcNewGeometry(triangle)");
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 8 * boxes.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 12 * boxes.size()));
    if (!vertices || !indices) throw_embree(device, "rtcSetNewGeometryBuffer");
    // Corner k has bit 0 = +x, bit 1 = +y, bit 2 = +z (box frame); two triangles per face.
    static constexpr unsigned kFaces[12][3] = {
        {0, 2, 3}, {0, 3, 1},  // -z
        {4, 5, 7}, {4, 7, 6},  // +z
        {0, 1, 5}, {0, 5, 4},  // -y
        {2, 6, 7}, {2, 7, 3},  // +y
        {0, 4, 6}, {0, 6, 2},  // -x
        {1, 3, 7}, {1, 7, 5},  // +x
    };
    // Outward normal of each face pair in the box frame.
    static constexpr float kFaceNormals[6][3] = {{0, 0, -1}, {0, 0, 1},  {0, -1, 0},
                                                 {0, 1, 0},  {-1, 0, 0}, {1, 0, 0}};
    std::vector<Surface> box_surfaces;
    box_surfaces.reserve(12 * boxes.size());
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      const BoxPrimitive& box = boxes[b];
      const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
      for (unsigned k = 0; k < 8; ++k) {
        const double lx = (k & 1u) ? box.half_extents.x() : -box.half_extents.x();
        const double ly = (k & 2u) ? box.half_extents.y() : -box.half_extents.y();
        const double lz = (k & 4u) ? box.half_extents.z() : -box.half_extents.z();
        float* v = vertices + 3 * (8 * b + k);
        v[0] = static_cast<float>(box.center.x() + c * lx - s * ly);
        v[1] = static_cast<float>(box.center.y() + s * lx + c * ly);
        v[2] = static_cast<float>(box.center.z() + lz);
      }
      for (unsigned f = 0; f < 12; ++f) {
        unsigned* tri = indices + 3 * (12 * b + f);
        for (int j = 0; j < 3; ++j) tri[j] = static_cast<unsigned>(8 * b) + kFaces[f][j];
        const float* ln = kFaceNormals[f / 2];
        const Eigen::Vector3f normal(static_cast<float>(c * ln[0] - s * ln[1]),
                                     static_cast<float>(s * ln[0] + c * ln[1]), ln[2]);
        Surface surf = surface_of(box.color, box.label);
        surf.flat = true;
        const float shade = lambert_shade(normal);
        for (int ch = 0; ch < 3; ++ch) surf.shaded[ch] = surf.albedo[ch] * shade;
        box_surfaces.push_back(surf);
      }
    }
    rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(g);
    attach(g, box_surfaces);
  }

  void add_static_analytic(const ScenePrimitives& primitives) {
    std::vector<Surface> prim_surfaces;
    for (const SpherePrimitive& s : primitives.spheres) {
      Analytic a;
      a.kind = Analytic::Kind::kSphere;
      a.cx = s.center.x();
      a.cy = s.center.y();
      a.cz = s.center.z();
      a.radius = s.radius_m;
      static_analytic.push_back(a);
      prim_surfaces.push_back(surface_of(s.color, s.label));
    }
    for (const CylinderPrimitive& cyl : primitives.cylinders) {
      Analytic a;
      a.kind = Analytic::Kind::kCylinder;
      a.cx = cyl.center.x();
      a.cy = cyl.center.y();
      a.radius = cyl.radius_m;
      a.z_min = cyl.z_min;
      a.z_max = cyl.z_max;
      static_analytic.push_back(a);
      prim_surfaces.push_back(surface_of(cyl.color, cyl.label));
    }
    if (static_analytic.empty()) return;
    RTCGeometry g = new_analytic_geometry(static_analytic);
    rtcCommitGeometry(g);
    attach(g, prim_surfaces);
  }

  // The person geometry always exists (two primitives); set_person moves and enables it.
  void add_person_geometry() {
    person_analytic.resize(2);
    person_analytic[0].kind = Analytic::Kind::kCylinder;
    person_analytic[1].kind = Analytic::Kind::kSphere;
    person_geometry = new_analytic_geometry(person_analytic);
    rtcCommitGeometry(person_geometry);
    rtcDisableGeometry(person_geometry);
    rtcAttachGeometryByID(person_scene, person_geometry, kPersonGeomId);
    rtcReleaseGeometry(person_geometry);
  }

  void commit(RTCScene s) {
    rtcCommitScene(s);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw_embree(device, "rtcCommitScene");
  }

  // Pixels [u_min, u_max] x [v_min, v_max] that may see the person (the whole image when its box
  // straddles the camera plane), or nothing.
  [[nodiscard]] std::optional<std::array<int, 4>> person_pixels(
      const Eigen::Isometry3d& world_T_camera) const;

  void render(const Eigen::Isometry3d& world_T_camera, double timestamp_s, geometry::Rng& rng,
              perception::RgbdFrame& frame) const;
  template <bool kNoise>
  void render_tiles(const Eigen::Isometry3d& world_T_camera, geometry::Rng& rng,
                    perception::RgbdFrame& frame) const;
};

Renderer::Renderer(const ScenePrimitives& primitives, CameraOptions camera, LaserOptions laser)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.camera = camera;
  m.laser = laser;
  m.normal = &detail::QuantileNormal::instance();
  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw std::runtime_error("Embree: rtcNewDevice failed");
  m.static_scene = rtcNewScene(m.device);
  m.person_scene = rtcNewScene(m.device);
  if (!m.static_scene || !m.person_scene) throw_embree(m.device, "rtcNewScene");
  rtcSetSceneBuildQuality(m.static_scene, RTC_BUILD_QUALITY_HIGH);
  m.add_boxes(primitives.boxes);
  m.add_static_analytic(primitives);
  m.commit(m.static_scene);
  m.add_person_geometry();
  m.commit(m.person_scene);
  if (m.surface_offset.size() > kPersonGeomId) {
    throw std::runtime_error("renderer: too many static geometries");
  }
  m.fill_surface_base();
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::set_person(const std::optional<Eigen::Vector2d>& position,
                          const PersonShape& shape) {
  Impl& m = *impl_;
  if (!position) {
    if (m.person_enabled) {
      rtcDisableGeometry(m.person_geometry);
      m.person_enabled = false;
      m.commit(m.person_scene);
    }
    return;
  }
  ScenePrimitives person;
  append_person(person, *position, shape);
  const CylinderPrimitive& body = person.cylinders.at(0);
  const SpherePrimitive& head = person.spheres.at(0);
  Analytic& cyl = m.person_analytic[0];
  cyl.cx = body.center.x();
  cyl.cy = body.center.y();
  cyl.radius = body.radius_m;
  cyl.z_min = body.z_min;
  cyl.z_max = body.z_max;
  Analytic& sph = m.person_analytic[1];
  sph.cx = head.center.x();
  sph.cy = head.center.y();
  sph.cz = head.center.z();
  sph.radius = head.radius_m;
  m.person_surfaces[0] = surface_of(body.color, body.label);
  m.person_surfaces[1] = surface_of(head.color, head.label);
  rtcCommitGeometry(m.person_geometry);
  if (!m.person_enabled) {
    rtcEnableGeometry(m.person_geometry);
    m.person_enabled = true;
  }
  m.commit(m.person_scene);
}

std::optional<std::array<int, 4>> Renderer::Impl::person_pixels(
    const Eigen::Isometry3d& world_T_camera) const {
  if (!person_enabled) return std::nullopt;
  const perception::CameraIntrinsics& k = camera.intrinsics;
  const Analytic& body = person_analytic[0];
  const Analytic& head = person_analytic[1];
  const double r = std::max(body.radius, head.radius) + 0.01;
  const Eigen::Vector3d lo(body.cx - r, body.cy - r, std::min(body.z_min, head.cz - head.radius));
  const Eigen::Vector3d hi(body.cx + r, body.cy + r, std::max(body.z_max, head.cz + head.radius));
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  double u_min = std::numeric_limits<double>::infinity(), v_min = u_min;
  double u_max = -u_min, v_max = -u_min;
  int behind = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d w((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d c = camera_T_world * w;
    if (c.z() <= 0.0) {
      ++behind;
      continue;
    }
    const Eigen::Vector2d px = k.project(c);
    u_min = std::min(u_min, px.x());
    u_max = std::max(u_max, px.x());
    v_min = std::min(v_min, px.y());
    v_max = std::max(v_max, px.y());
  }
  if (behind == 8) return std::nullopt;  // wholly behind the camera
  if (behind > 0) return std::array<int, 4>{0, k.width, 0, k.height};
  // One pixel of margin for rounding; clamp to the image so that the ints cannot overflow.
  auto clamp_to = [](double x, int limit) {
    return static_cast<int>(std::clamp(std::floor(x), -1.0, static_cast<double>(limit)));
  };
  return std::array<int, 4>{clamp_to(u_min - 1.0, k.width), clamp_to(u_max + 1.0, k.width),
                            clamp_to(v_min - 1.0, k.height), clamp_to(v_max + 1.0, k.height)};
}

void Renderer::Impl::render(const Eigen::Isometry3d& world_T_camera, double timestamp_s,
                            geometry::Rng& rng, perception::RgbdFrame& frame) const {
  const perception::CameraIntrinsics& k = camera.intrinsics;
  const int width = std::max(0, k.width), height = std::max(0, k.height);
  frame.timestamp_s = timestamp_s;
  frame.intrinsics = k;
  frame.world_T_camera = world_T_camera;
  const std::size_t n_pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  // Every pixel is written below: resizing keeps the buffers of a reused frame.
  frame.rgb.resize(3 * n_pixels);
  frame.depth_m.resize(n_pixels);
  frame.labels.resize(n_pixels);
  if (n_pixels == 0) return;
  if (camera.depth_noise) {
    render_tiles<true>(world_T_camera, rng, frame);
  } else {
    render_tiles<false>(world_T_camera, rng, frame);
  }
}

template <bool kNoise>
void Renderer::Impl::render_tiles(const Eigen::Isometry3d& world_T_camera, geometry::Rng& rng,
                                  perception::RgbdFrame& frame) const {
  const perception::CameraIntrinsics& k = camera.intrinsics;
  const int width = k.width, height = k.height;
  // Pixel (u, v) looks along world_R_camera (a_u, b_v, 1) = col_dir[u] + row_dir[v].
  const Eigen::Matrix3f rot = world_T_camera.linear().cast<float>();
  std::vector<Eigen::Vector3f> col_dir(static_cast<std::size_t>(width) + 1);
  std::vector<Eigen::Vector3f> row_dir(static_cast<std::size_t>(height) + 1);
  for (int u = 0; u <= width; ++u) {
    col_dir[u] = rot.col(2) + static_cast<float>((u - k.cx) / k.fx) * rot.col(0);
  }
  for (int v = 0; v <= height; ++v) row_dir[v] = static_cast<float>((v - k.cy) / k.fy) * rot.col(1);
  // The same per axis, padded past the image edge by a tile (the last column / row repeated),
  // so that a packet's directions are plain sums of contiguous floats.
  std::vector<float> col_xyz(3 * (static_cast<std::size_t>(width) + 8));
  std::vector<float> row_xyz(3 * (static_cast<std::size_t>(height) + 8));
  const std::size_t col_stride = static_cast<std::size_t>(width) + 8;
  const std::size_t row_stride = static_cast<std::size_t>(height) + 8;
  for (std::size_t u = 0; u < col_stride; ++u) {
    const Eigen::Vector3f& c = col_dir[std::min<std::size_t>(u, width)];
    for (int a = 0; a < 3; ++a) col_xyz[a * col_stride + u] = c[a];
  }
  for (std::size_t v = 0; v < row_stride; ++v) {
    const Eigen::Vector3f& r = row_dir[std::min<std::size_t>(v, height)];
    for (int a = 0; a < 3; ++a) row_xyz[a * row_stride + v] = r[a];
  }
  const float* const col_x = col_xyz.data();
  const float* const col_y = col_x + col_stride;
  const float* const col_z = col_y + col_stride;
  const float* const row_x = row_xyz.data();
  const float* const row_y = row_x + row_stride;
  const float* const row_z = row_y + row_stride;
  const Eigen::Vector3f origin = world_T_camera.translation().cast<float>();
  const float min_depth = static_cast<float>(k.min_depth_m);
  const float max_depth = static_cast<float>(k.max_depth_m);
  // Kinect axial noise sigma(z) = a + b (z - c)^2, drawn in the order pixels are shaded below.
  const float noise_a = static_cast<float>(camera.noise_a_m);
  const float noise_b = static_cast<float>(camera.noise_b_per_m);
  const float noise_c = static_cast<float>(camera.noise_c_m);
  detail::NormalStream gauss(*normal, rng);

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

  // 8x8 pixel tiles traced as one coherent stream of four 16-ray packets (4x4 pixels each).
  constexpr int kSide = 2;
  constexpr int kTile = 4 * kSide;
  constexpr int kPackets = kSide * kSide;
  alignas(64) RTCRayHit16 packets[kPackets];
  for (RTCRayHit16& packet : packets) {
    for (int j = 0; j < 16; ++j) {
      packet.ray.org_x[j] = origin.x();
      packet.ray.org_y[j] = origin.y();
      packet.ray.org_z[j] = origin.z();
      packet.ray.time[j] = 0.0f;
      packet.ray.mask[j] = 0xffffffffu;
      packet.ray.id[j] = static_cast<unsigned>(j);
      packet.ray.flags[j] = 0;
      packet.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
    }
  }
  std::uint8_t* const rgb_out = frame.rgb.data();
  float* const depth_out = frame.depth_m.data();
  std::uint16_t* const label_out = frame.labels.data();
  const std::optional<std::array<int, 4>> person_rect = person_pixels(world_T_camera);
  for (int ty = 0; ty < height; ty += kTile) {
    for (int tx = 0; tx < width; tx += kTile) {
      for (int q = 0; q < kPackets; ++q) {
        RTCRayHit16& packet = packets[q];
        const int u0 = tx + 4 * (q % kSide), v0 = ty + 4 * (q / kSide);
        for (int row = 0; row < 4; ++row) {
          const int v = v0 + row;
          const float rx = row_x[v], ry = row_y[v], rz = row_z[v];
          for (int col = 0; col < 4; ++col) {
            const int j = 4 * row + col;
            packet.ray.dir_x[j] = col_x[u0 + col] + rx;
            packet.ray.dir_y[j] = col_y[u0 + col] + ry;
            packet.ray.dir_z[j] = col_z[u0 + col] + rz;
            packet.ray.tnear[j] = 0.0f;
            // tnear > tfar: inactive (outside the image).
            packet.ray.tfar[j] = (u0 + col < width && v < height) ? kCameraFarM : -1.0f;
            packet.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
          }
        }
      }
      rtcIntersectNM(static_scene, &context, reinterpret_cast<RTCRayHitN*>(packets), 16, kPackets,
                     sizeof(RTCRayHit16));
      // The same rays, now limited to the static hit, against the person.
      if (person_rect && tx <= (*person_rect)[1] && tx + kTile > (*person_rect)[0] &&
          ty <= (*person_rect)[3] && ty + kTile > (*person_rect)[2]) {
        rtcIntersectNM(person_scene, &context, reinterpret_cast<RTCRayHitN*>(packets), 16, kPackets,
                       sizeof(RTCRayHit16));
      }
      for (int q = 0; q < kPackets; ++q) {
        const RTCRayHit16& packet = packets[q];
        const int u0 = tx + 4 * (q % kSide), v0 = ty + 4 * (q / kSide);
        for (int row = 0; row < 4; ++row) {
          const int v = v0 + row;
          if (v >= height) break;
          const std::size_t p0 = static_cast<std::size_t>(v) * width;
          const int n_cols = std::min(4, width - u0);
          for (int col = 0; col < n_cols; ++col) {
            const int j = 4 * row + col;
            const std::size_t p = p0 + static_cast<std::size_t>(u0 + col);
            // A miss keeps tfar = kCameraFarM (no depth) and reads the black background.
            const unsigned geom = packet.hit.geomID[j];
            const unsigned slot = std::min(geom, kBackgroundSlot);
            const Surface& s =
                surface_base[slot][slot == kBackgroundSlot ? 0u : packet.hit.primID[j]];
            const float t = packet.ray.tfar[j];
            float z = (t >= min_depth && t <= max_depth) ? t : 0.0f;
            if (kNoise && z != 0.0f) {
              // A reading pushed outside [min, max] by the noise becomes invalid.
              const float dz = z - noise_c;
              z += (noise_a + noise_b * dz * dz) * gauss.next();
              if (!(z >= min_depth && z <= max_depth)) z = 0.0f;
            }
            depth_out[p] = z;
            label_out[p] = s.label;
            const float falloff = 1.0f / (1.0f + kFalloffPerM * t);
            float r = s.shaded[0], g = s.shaded[1], bl = s.shaded[2];
            if (!s.flat) {
              // Curved surface: Lambertian with the normal turned towards the camera.
              Eigen::Vector3f n(packet.hit.Ng_x[j], packet.hit.Ng_y[j], packet.hit.Ng_z[j]);
              const Eigen::Vector3f d(packet.ray.dir_x[j], packet.ray.dir_y[j],
                                      packet.ray.dir_z[j]);
              const float norm = n.norm();
              n = norm > 0.0f ? Eigen::Vector3f(n / norm) : Eigen::Vector3f(-d.normalized());
              if (n.dot(d) > 0.0f) n = -n;
              const float shade = lambert_shade(n);
              r = s.albedo[0] * shade;
              g = s.albedo[1] * shade;
              bl = s.albedo[2] * shade;
            }
            std::uint8_t* rgb = rgb_out + 3 * p;
            rgb[0] = static_cast<std::uint8_t>(std::min(255.0f, r * falloff + 0.5f));
            rgb[1] = static_cast<std::uint8_t>(std::min(255.0f, g * falloff + 0.5f));
            rgb[2] = static_cast<std::uint8_t>(std::min(255.0f, bl * falloff + 0.5f));
          }
        }
      }
    }
  }
}

perception::RgbdFrame Renderer::render_rgbd(const Eigen::Isometry3d& world_T_camera,
                                            double timestamp_s, geometry::Rng& rng) const {
  perception::RgbdFrame frame;
  impl_->render(world_T_camera, timestamp_s, rng, frame);
  return frame;
}

void Renderer::render_rgbd(const Eigen::Isometry3d& world_T_camera, double timestamp_s,
                           geometry::Rng& rng, perception::RgbdFrame& frame) const {
  impl_->render(world_T_camera, timestamp_s, rng, frame);
}

mapping::LaserScan Renderer::scan(const geometry::Pose2& world_T_laser, double timestamp_s,
                                  geometry::Rng& rng) const {
  const Impl& m = *impl_;
  const LaserOptions& o = m.laser;
  mapping::LaserScan out;
  out.timestamp_s = timestamp_s;
  out.world_T_laser = world_T_laser;
  out.height_m = o.height_m;
  out.range_min_m = o.range_min_m;
  out.range_max_m = o.range_max_m;
  out.angle_increment_rad = geometry::deg_to_rad(o.step_deg);
  out.angle_min_rad = -0.5 * geometry::deg_to_rad(o.fov_deg);
  const auto n_beams = static_cast<std::size_t>(std::llround(o.fov_deg / o.step_deg)) + 1;
  out.ranges_m.assign(n_beams, mapping::LaserScan::no_return());

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) int valid[16];
  alignas(64) RTCRayHit16 packet;
  const float range_max = static_cast<float>(o.range_max_m);
  for (std::size_t first = 0; first < n_beams; first += 16) {
    for (std::size_t j = 0; j < 16; ++j) {
      const std::size_t i = first + j;
      valid[j] = i < n_beams ? -1 : 0;
      const double bearing = world_T_laser.yaw + out.bearing(std::min(i, n_beams - 1));
      packet.ray.org_x[j] = static_cast<float>(world_T_laser.x);
      packet.ray.org_y[j] = static_cast<float>(world_T_laser.y);
      packet.ray.org_z[j] = static_cast<float>(o.height_m);
      packet.ray.dir_x[j] = static_cast<float>(std::cos(bearing));
      packet.ray.dir_y[j] = static_cast<float>(std::sin(bearing));
      packet.ray.dir_z[j] = 0.0f;
      packet.ray.tnear[j] = 0.0f;
      packet.ray.tfar[j] = range_max;
      packet.ray.time[j] = 0.0f;
      packet.ray.mask[j] = 0xffffffffu;
      packet.ray.id[j] = static_cast<unsigned>(j);
      packet.ray.flags[j] = 0;
      packet.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, m.static_scene, &context, &packet);
    if (m.person_enabled) rtcIntersect16(valid, m.person_scene, &context, &packet);
    for (std::size_t j = 0; j < 16 && first + j < n_beams; ++j) {
      if (packet.hit.geomID[j] == RTC_INVALID_GEOMETRY_ID) continue;
      const double r = packet.ray.tfar[j];
      // Closer than the minimum range: the sensor reports an invalid reading.
      out.ranges_m[first + j] =
          r < o.range_min_m ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(r);
    }
  }
  if (o.noise) {
    for (float& r : out.ranges_m) {
      if (!std::isfinite(r)) continue;
      const double noisy = r + o.sigma_m * geometry::standard_normal(rng);
      r = static_cast<float>(std::clamp(noisy, o.range_min_m, o.range_max_m));
    }
  }
  return out;
}

const CameraOptions& Renderer::camera_options() const { return impl_->camera; }
const LaserOptions& Renderer::laser_options() const { return impl_->laser; }

}  // namespace coseek::sim
