// Simulated RGB-D camera and planar laser over the scene primitives.
//
// Camera: primary visibility is rasterised exactly, with no sampling approximation. Pixel (u, v)
// sees the camera-frame ray r = (a_u, b_v, 1), a_u = (u - cx) / fx, b_v = (v - cy) / fy. A box face
// is a convex polygon in a plane n . x = d; a pixel sees it where r lies inside the cone of the
// (near-clipped) polygon, i.e. (e_i . r) >= 0 for the plane e_i through the camera centre and
// each edge, and there 1 / z = q . r is linear in (a_u, b_v): the face is drawn row by row as
// spans, keeping the larger 1 / z (nearer) per pixel. Only faces turned towards the camera are
// drawn (the box is convex and closed), and boxes wholly outside the view frustum are skipped.
// Spheres and vertical cylinders (apples, the person) are then ray cast analytically in double
// precision over the pixels their bounding box projects to, against the depth found so far. A
// final pass turns 1 / z into depth, adds the noise and writes colour and labels row by row.
// The depth z along the optical axis equals the ray parameter t of r, so it is the depth image.
//
// Laser: Embree 3. Boxes are one triangle mesh (12 triangles each), spheres and cylinders one
// user geometry with exact analytic intersection; the person is a second user geometry in a scene
// of its own that set_person() updates and enables or disables.
//
// The per-pixel work is also compiled for AVX2 and chosen at run time where the CPU has it; both
// builds do the same IEEE operations in the same order (no FMA), so they give the same bytes.
//
// Each call is single-threaded and uses no mutable state besides the Embree scene and per-thread
// scratch buffers, so one Renderer can be used const from several threads at once.

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "coseek/sim/sensors.hpp"
#include "render_noise.hpp"

// The per-pixel kernels are also built for AVX2 (x86-64 with GCC or Clang) and picked at run time.
#if defined(__x86_64__) && defined(__GNUC__)
#define COSEEK_RENDER_AVX2 1
#include <immintrin.h>
#else
#define COSEEK_RENDER_AVX2 0
#endif

namespace coseek::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Camera rays end here: far beyond any indoor scene.
constexpr double kCameraFarM = 1000.0;
// Geometry id of the person in its own Embree scene (distinct from every static geometry id).
constexpr unsigned kPersonGeomId = 8;
// Box faces nearer to the camera plane than this (m) are clipped away (the camera never gets
// this close to a surface; it keeps the projected polygon finite).
constexpr double kNearM = 1e-4;
// A face whose plane passes closer than this to the camera centre (m) is seen edge-on: skipped.
constexpr double kEdgeOnM = 1e-9;

// Shading: ambient plus Lambertian against one fixed light (world frame, pointing towards the
// light: from above, slightly oblique so that wall orientations differ), with a slight falloff.
constexpr float kAmbient = 0.35f;
constexpr float kDiffuse = 0.65f;
constexpr float kFalloffPerM = 0.04f;
const Eigen::Vector3f kLightDir = Eigen::Vector3f(0.35f, 0.25f, 0.9f).normalized();

[[nodiscard]] float lambert_shade(const Eigen::Vector3f& unit_normal) {
  return kAmbient + kDiffuse * std::max(0.0f, unit_normal.dot(kLightDir));
}

// Colour and label of a camera primitive. Box faces are flat: their colour is shaded once.
struct Surface {
  std::array<float, 3> albedo{0.0f, 0.0f, 0.0f};
  std::array<float, 3> shaded{0.0f, 0.0f, 0.0f};  // albedo * (ambient + diffuse * lambert)
  Label label = 0;
};

// A box face's shaded colour and label for the per-pixel lookup of shade(): 16 bytes, one load.
struct FaceShade {
  float red = 0.0f, green = 0.0f, blue = 0.0f;
  std::uint32_t label = 0;
};
static_assert(sizeof(FaceShade) == 16, "one 16-byte load per pixel");

// The pixel's colour with the distance falloff at depth `t_m`, rounded, as R | G << 8 | B << 16.
// One definition for the box faces and the curved surfaces, so both get the same arithmetic.
__attribute__((always_inline)) inline std::uint32_t pack_colour(float red, float green, float blue,
                                                                float t_m) {
  const float falloff = 1.0f / (1.0f + kFalloffPerM * t_m);
  const float r = std::min(red * falloff + 0.5f, 255.0f);
  const float g = std::min(green * falloff + 0.5f, 255.0f);
  const float b = std::min(blue * falloff + 0.5f, 255.0f);
  return static_cast<std::uint32_t>(static_cast<std::int32_t>(r)) |
         (static_cast<std::uint32_t>(static_cast<std::int32_t>(g)) << 8) |
         (static_cast<std::uint32_t>(static_cast<std::int32_t>(b)) << 16);
}

#if COSEEK_RENDER_AVX2
// The table entries of faces `lo` and `hi` (four floats each) in the low and high lanes.
__attribute__((target("avx2"), always_inline)) inline __m256 face_pair_avx2(const float* table,
                                                                            std::uint32_t lo,
                                                                            std::uint32_t hi) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(table + 4 * std::size_t{lo})),
                              _mm_loadu_ps(table + 4 * std::size_t{hi}), 1);
}

// One row of shade() in the AVX2 build, eight pixels at a time: each pixel's box face (or
// "nothing") from its id and 1 / z, the face's shaded colour and label loaded from the table,
// the depth t (0 where nothing is hit) and the colour packed as pack_colour does it, with the
// same IEEE operations in the same order (no FMA in this target). Curved surfaces are written over
// afterwards by the caller.
__attribute__((target("avx2"))) void shade_faces_row_avx2(const float* depth,
                                                          const std::uint32_t* ids, int width,
                                                          std::uint32_t n_faces,
                                                          const FaceShade* faces, float* t,
                                                          std::uint8_t* rgb, Label* labels) {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256 falloff_per_m = _mm256_set1_ps(kFalloffPerM);
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 top = _mm256_set1_ps(255.0f);
  // Unsigned id < n_faces as a signed compare of both shifted by 2^31.
  const __m256i bias = _mm256_set1_epi32(static_cast<int>(0x80000000u));
  const __m256i none = _mm256_set1_epi32(static_cast<int>(n_faces));
  const __m256i none_biased = _mm256_xor_si256(none, bias);
  const float* const table = &faces[0].red;
  // R, G, B of each 32-bit R | G << 8 | B << 16: twelve bytes per lane, then four zeros.
  const __m256i to_rgb = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0,
                                          1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  alignas(32) std::uint32_t face[8];
  int u = 0;
  for (; u + 8 <= width; u += 8) {
    const __m256 inv = _mm256_loadu_ps(depth + u);
    const __m256i id = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ids + u));
    const __m256 hit_mask = _mm256_cmp_ps(inv, zero, _CMP_GT_OQ);
    const __m256i face_mask = _mm256_and_si256(
        _mm256_castps_si256(hit_mask), _mm256_cmpgt_epi32(none_biased, _mm256_xor_si256(id, bias)));
    const __m256i f = _mm256_blendv_epi8(none, id, face_mask);
    // The eight table entries (pixel k in the low lane, k + 4 in the high one), transposed to
    // one register per channel.
    _mm256_store_si256(reinterpret_cast<__m256i*>(face), f);
    const __m256 e0 = face_pair_avx2(table, face[0], face[4]);
    const __m256 e1 = face_pair_avx2(table, face[1], face[5]);
    const __m256 e2 = face_pair_avx2(table, face[2], face[6]);
    const __m256 e3 = face_pair_avx2(table, face[3], face[7]);
    const __m256d rg01 = _mm256_castps_pd(_mm256_unpacklo_ps(e0, e1));
    const __m256d bl01 = _mm256_castps_pd(_mm256_unpackhi_ps(e0, e1));
    const __m256d rg23 = _mm256_castps_pd(_mm256_unpacklo_ps(e2, e3));
    const __m256d bl23 = _mm256_castps_pd(_mm256_unpackhi_ps(e2, e3));
    const __m256 red = _mm256_castpd_ps(_mm256_unpacklo_pd(rg01, rg23));
    const __m256 green = _mm256_castpd_ps(_mm256_unpackhi_pd(rg01, rg23));
    const __m256 blue = _mm256_castpd_ps(_mm256_unpacklo_pd(bl01, bl23));
    const __m256i label = _mm256_castpd_si256(_mm256_unpackhi_pd(bl01, bl23));
    _mm_storeu_si128(
        reinterpret_cast<__m128i*>(labels + u),
        _mm_packus_epi32(_mm256_castsi256_si128(label), _mm256_extracti128_si256(label, 1)));
    const __m256 hit = _mm256_and_ps(hit_mask, one);
    const __m256 tu = _mm256_div_ps(hit, _mm256_add_ps(inv, _mm256_sub_ps(one, hit)));
    _mm256_storeu_ps(t + u, tu);
    const __m256 falloff = _mm256_div_ps(one, _mm256_add_ps(one, _mm256_mul_ps(falloff_per_m, tu)));
    const __m256i r =
        _mm256_cvttps_epi32(_mm256_min_ps(_mm256_add_ps(_mm256_mul_ps(red, falloff), half), top));
    const __m256i g =
        _mm256_cvttps_epi32(_mm256_min_ps(_mm256_add_ps(_mm256_mul_ps(green, falloff), half), top));
    const __m256i b =
        _mm256_cvttps_epi32(_mm256_min_ps(_mm256_add_ps(_mm256_mul_ps(blue, falloff), half), top));
    const __m256i colour =
        _mm256_or_si256(r, _mm256_or_si256(_mm256_slli_epi32(g, 8), _mm256_slli_epi32(b, 16)));
    // 24 bytes: the low lane's twelve (its four zeros are written over by the high lane's).
    const __m256i bytes = _mm256_shuffle_epi8(colour, to_rgb);
    const __m128i high = _mm256_extracti128_si256(bytes, 1);
    const auto last = static_cast<std::uint32_t>(_mm_extract_epi32(high, 2));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(rgb + 3 * u), _mm256_castsi256_si128(bytes));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(rgb + 3 * u + 12), high);
    std::memcpy(rgb + 3 * u + 20, &last, 4);
  }
  for (; u < width; ++u) {
    const float inv = depth[u];
    const std::uint32_t f = ((inv > 0.0f) & (ids[u] < n_faces)) ? ids[u] : n_faces;
    labels[u] = static_cast<Label>(faces[f].label);
    const float hit = static_cast<float>(inv > 0.0f);
    const float tu = hit / (inv + (1.0f - hit));
    t[u] = tu;
    const std::uint32_t colour = pack_colour(faces[f].red, faces[f].green, faces[f].blue, tu);
    for (int ch = 0; ch < 3; ++ch) rgb[3 * u + ch] = static_cast<std::uint8_t>(colour >> (8 * ch));
  }
}

// The depth of one row with noise in the AVX2 build, eight pixels at a time: the noise samples
// straight from the counter-based words of shade() (group g of the row is mix64(row_seed + g)),
// then the same IEEE operations as shade()'s loop, in the same order.
__attribute__((target("avx2"))) void noisy_depth_row_avx2(
    const float* t, int width, std::uint64_t row_seed, const float* levels, float min_depth,
    float max_depth, float noise_a, float noise_b, float noise_c, float* depth) {
  constexpr int kBits = detail::QuantileNormal::kBits;
  constexpr std::uint64_t kMask = detail::QuantileNormal::kLevels - 1;
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 lo = _mm256_set1_ps(min_depth), hi = _mm256_set1_ps(max_depth);
  const __m256 a = _mm256_set1_ps(noise_a), b = _mm256_set1_ps(noise_b);
  const __m256 c = _mm256_set1_ps(noise_c);
  int u = 0;
  for (; u + 8 <= width; u += 8) {
    const std::uint64_t g = static_cast<std::uint64_t>(u / 4);
    const std::uint64_t w0 = coseek::mix64(row_seed + g);
    const std::uint64_t w1 = coseek::mix64(row_seed + g + 1);
    const __m256 gauss = _mm256_setr_ps(
        levels[w0 & kMask], levels[(w0 >> kBits) & kMask], levels[(w0 >> (2 * kBits)) & kMask],
        levels[(w0 >> (3 * kBits)) & kMask], levels[w1 & kMask], levels[(w1 >> kBits) & kMask],
        levels[(w1 >> (2 * kBits)) & kMask], levels[(w1 >> (3 * kBits)) & kMask]);
    const __m256 tu = _mm256_loadu_ps(t + u);
    const __m256 in_range =
        _mm256_and_ps(_mm256_cmp_ps(tu, lo, _CMP_GE_OQ), _mm256_cmp_ps(tu, hi, _CMP_LE_OQ));
    const __m256 z = _mm256_mul_ps(tu, _mm256_and_ps(in_range, one));
    const __m256 dz = _mm256_sub_ps(z, c);
    const __m256 sigma = _mm256_add_ps(a, _mm256_mul_ps(_mm256_mul_ps(b, dz), dz));
    const __m256 noisy = _mm256_add_ps(z, _mm256_mul_ps(sigma, gauss));
    const __m256 valid = _mm256_and_ps(
        _mm256_cmp_ps(z, zero, _CMP_NEQ_UQ),
        _mm256_and_ps(_mm256_cmp_ps(noisy, lo, _CMP_GE_OQ), _mm256_cmp_ps(noisy, hi, _CMP_LE_OQ)));
    _mm256_storeu_ps(depth + u, _mm256_mul_ps(noisy, _mm256_and_ps(valid, one)));
  }
  for (; u < width; ++u) {
    const std::uint64_t w = coseek::mix64(row_seed + static_cast<std::uint64_t>(u / 4));
    const float gauss = levels[(w >> (kBits * (u % 4))) & kMask];
    const float z = t[u] * static_cast<float>((t[u] >= min_depth) & (t[u] <= max_depth));
    const float dz = z - noise_c;
    const float noisy = z + (noise_a + noise_b * dz * dz) * gauss;
    depth[u] =
        noisy * static_cast<float>((z != 0.0f) & (noisy >= min_depth) & (noisy <= max_depth));
  }
}
#endif

Surface surface_of(const Rgb& color, Label label) {
  Surface s;
  for (int c = 0; c < 3; ++c) s.albedo[c] = static_cast<float>(color[c]);
  s.label = label;
  return s;
}

// A box for the camera: world corners (bit 0 = +x, bit 1 = +y, bit 2 = +z in the box frame) and
// its six faces as outward unit normals n with offsets d (n . x = d on the face).
struct RasterBox {
  std::array<Eigen::Vector3d, 8> corners;
  std::array<Eigen::Vector3d, 6> normals;
  std::array<double, 6> offsets{};
};

// Corners of face f in order around it, and the face's outward normal, in the box frame.
constexpr int kFaceCorners[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                    {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
constexpr double kFaceNormals[6][3] = {{0, 0, -1}, {0, 0, 1},  {0, -1, 0},
                                       {0, 1, 0},  {-1, 0, 0}, {1, 0, 0}};

// One analytic primitive: a sphere or a vertical cylinder with caps.
struct Analytic {
  enum class Kind { kSphere, kCylinder } kind = Kind::kSphere;
  double cx = 0.0, cy = 0.0, cz = 0.0;  // sphere centre; cylinder axis at (cx, cy)
  double radius = 0.0;
  double z_min = 0.0, z_max = 0.0;  // cylinder only

  [[nodiscard]] double bottom() const { return kind == Kind::kSphere ? cz - radius : z_min; }
  [[nodiscard]] double top() const { return kind == Kind::kSphere ? cz + radius : z_max; }
};

// Nearest intersection of the ray with `a` in [tnear, tfar]; returns false if none. `n` gets the
// outward (unnormalised) normal.
__attribute__((always_inline)) inline bool intersect_analytic(const Analytic& a, double ox,
                                                              double oy, double oz, double dx,
                                                              double dy, double dz, double tnear,
                                                              double tfar, double& t_hit,
                                                              double n[3]) {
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
  // Pad by a float ulp-scale margin so that the float box encloses the double surface.
  constexpr double kPad = 1e-4;
  b->lower_x = static_cast<float>(a.cx - a.radius - kPad);
  b->lower_y = static_cast<float>(a.cy - a.radius - kPad);
  b->lower_z = static_cast<float>(a.bottom() - kPad);
  b->upper_x = static_cast<float>(a.cx + a.radius + kPad);
  b->upper_y = static_cast<float>(a.cy + a.radius + kPad);
  b->upper_z = static_cast<float>(a.top() + kPad);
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

// The image being rasterised: pixel centres' ray coordinates and the per-pixel nearest surface.
struct RasterTarget {
  int width = 0, height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  const float* a = nullptr;      // a_u, one per column
  const float* b = nullptr;      // b_v, one per row
  float* inv_depth = nullptr;    // 1 / z of the nearest surface so far; 0 where nothing yet
  std::uint32_t* ids = nullptr;  // which surface (valid where inv_depth > 0)
};

// The view frustum's four side planes with two pixels of margin, through the camera centre:
// a_min z <= x <= a_max z, b_min z <= y <= b_max z (camera frame).
struct SidePlanes {
  double a_min, a_max, b_min, b_max;
  SidePlanes(int width, int height, double fx, double fy, double cx, double cy)
      : a_min((-2.0 - cx) / fx),
        a_max((width + 1.0 - cx) / fx),
        b_min((-2.0 - cy) / fy),
        b_max((height + 1.0 - cy) / fy) {}
  // The planes camera-frame point p lies beyond: bit 0 left (x), 1 right, 2 top (y), 3 bottom.
  [[nodiscard]] unsigned outside(const Eigen::Vector3d& p) const {
    return (p.x() < a_min * p.z() ? 1u : 0u) | (p.x() > a_max * p.z() ? 2u : 0u) |
           (p.y() < b_min * p.z() ? 4u : 0u) | (p.y() > b_max * p.z() ? 8u : 0u);
  }
};

// Keeps the part of the polygon `in` (n vertices, camera frame) with z >= kNearM; returns the
// number of vertices written to `out` (room for 2 n).
int clip_near(const Eigen::Vector3d* in, int n, Eigen::Vector3d* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = in[i];
    const Eigen::Vector3d& q = in[(i + 1) % n];
    const bool p_in = p.z() >= kNearM, q_in = q.z() >= kNearM;
    if (p_in) out[m++] = p;
    if (p_in != q_in) {
      Eigen::Vector3d x = p + (kNearM - p.z()) / (q.z() - p.z()) * (q - p);
      x.z() = kNearM;
      out[m++] = x;
    }
  }
  return m;
}

// Draws the convex polygon `poly` (n vertices, camera frame, z >= kNearM) as surface `id` with
// inverse depth 1 / z = q . (a, b, 1), wherever it is nearer than what the target holds.
__attribute__((always_inline)) inline void fill_polygon(const RasterTarget& t,
                                                        const Eigen::Vector3d* poly, int n,
                                                        const Eigen::Vector3d& q,
                                                        std::uint32_t id) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) centroid += poly[i];
  // Edge planes through the camera centre, oriented so that rays inside the cone give >= 0.
  std::array<float, 8> ex{}, ey{}, ez{};
  int m = 0;
  double v_lo = std::numeric_limits<double>::infinity(), v_hi = -v_lo;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = poly[i];
    const double v = t.cy + t.fy * p.y() / p.z();
    v_lo = std::min(v_lo, v);
    v_hi = std::max(v_hi, v);
    Eigen::Vector3d e = p.cross(poly[(i + 1) % n]);
    const double len = e.norm();
    if (!(len > 1e-12 * p.squaredNorm())) continue;  // repeated vertex
    e /= e.dot(centroid) >= 0.0 ? len : -len;
    ex[m] = static_cast<float>(e.x());
    ey[m] = static_cast<float>(e.y());
    ez[m] = static_cast<float>(e.z());
    ++m;
  }
  if (m < 3) return;
  const int v0 = static_cast<int>(std::clamp(std::floor(v_lo), 0.0, t.height - 1.0));
  const int v1 = static_cast<int>(std::clamp(std::ceil(v_hi), 0.0, t.height - 1.0));
  const float qx = static_cast<float>(q.x()), qy = static_cast<float>(q.y());
  const float qz = static_cast<float>(q.z());
  const float* const a = t.a;
  const int last = t.width - 1;
  for (int v = v0; v <= v1; ++v) {
    const float bv = t.b[v];
    std::array<float, 8> ec{};
    // The row's span from the edges (a >= or <= a bound each), then made exact against the
    // per-pixel test below, which alone decides coverage.
    double a_lo = -std::numeric_limits<double>::infinity(), a_hi = -a_lo;
    bool empty = false;
    for (int k = 0; k < m; ++k) {
      ec[k] = ey[k] * bv + ez[k];
      if (ex[k] > 0.0f) {
        a_lo = std::max(a_lo, -static_cast<double>(ec[k]) / ex[k]);
      } else if (ex[k] < 0.0f) {
        a_hi = std::min(a_hi, -static_cast<double>(ec[k]) / ex[k]);
      } else if (ec[k] < 0.0f) {
        empty = true;
      }
    }
    if (empty || a_lo > a_hi) continue;
    auto inside = [&](int u) {
      const float au = a[u];
      for (int k = 0; k < m; ++k) {
        if (ex[k] * au + ec[k] < 0.0f) return false;
      }
      return true;
    };
    int lo = static_cast<int>(std::clamp(std::ceil(t.cx + t.fx * a_lo), 0.0, 1.0 * last));
    int hi = static_cast<int>(std::clamp(std::floor(t.cx + t.fx * a_hi), 0.0, 1.0 * last));
    if (lo > hi) continue;
    while (lo <= hi && !inside(lo)) ++lo;
    if (lo > hi) continue;
    while (lo > 0 && inside(lo - 1)) --lo;
    while (!inside(hi)) --hi;
    while (hi < last && inside(hi + 1)) ++hi;
    float* __restrict row_inv = t.inv_depth + static_cast<std::size_t>(v) * t.width;
    std::uint32_t* __restrict row_ids = t.ids + static_cast<std::size_t>(v) * t.width;
    const float base = qy * bv + qz;
    // Written branch-free (with masks) so that the compiler vectorises it.
    for (int u = lo; u <= hi; ++u) {
      const float inv = qx * a[u] + base;
      const float held = row_inv[u];
      const std::uint32_t nearer = 0u - static_cast<std::uint32_t>(inv > held);
      row_inv[u] = held < inv ? inv : held;
      row_ids[u] = (id & nearer) | (row_ids[u] & ~nearer);
    }
  }
}

// Pixels [u0, u1] x [v0, v1] (inclusive, inside the image) where the axis-aligned box [lo, hi]
// (world) may be seen; false when it is wholly behind the camera or outside the image.
bool projected_rect(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                    const Eigen::Isometry3d& camera_T_world, const RasterTarget& t,
                    std::array<int, 4>& rect) {
  double u_min = std::numeric_limits<double>::infinity(), v_min = u_min;
  double u_max = -u_min, v_max = -u_min;
  int behind = 0;
  const SidePlanes planes(t.width, t.height, t.fx, t.fy, t.cx, t.cy);
  unsigned outside_all = 0xfu;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d w((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d c = camera_T_world * w;
    outside_all &= planes.outside(c);
    if (c.z() <= kNearM) {
      ++behind;
      continue;
    }
    u_min = std::min(u_min, t.cx + t.fx * c.x() / c.z());
    u_max = std::max(u_max, t.cx + t.fx * c.x() / c.z());
    v_min = std::min(v_min, t.cy + t.fy * c.y() / c.z());
    v_max = std::max(v_max, t.cy + t.fy * c.y() / c.z());
  }
  if (behind == 8) return false;
  // Wholly beyond one side plane (which passes through the camera centre, so this holds for a
  // box straddling the camera plane too): no pixel's ray can reach it.
  if (outside_all != 0u) return false;
  if (behind > 0) {  // straddles the camera plane: the whole image
    rect = {0, t.width - 1, 0, t.height - 1};
    return true;
  }
  // One pixel of margin for rounding.
  if (u_max + 1.0 < 0.0 || v_max + 1.0 < 0.0 || u_min - 1.0 > t.width - 1.0 ||
      v_min - 1.0 > t.height - 1.0) {
    return false;
  }
  rect = {static_cast<int>(std::max(0.0, std::floor(u_min - 1.0))),
          static_cast<int>(std::min(t.width - 1.0, std::ceil(u_max + 1.0))),
          static_cast<int>(std::max(0.0, std::floor(v_min - 1.0))),
          static_cast<int>(std::min(t.height - 1.0, std::ceil(v_max + 1.0)))};
  return true;
}

// Per-thread buffers of the camera (kept between frames: no allocation once sized).
struct CameraScratch {
  std::vector<std::uint32_t> ids;
  std::vector<float> a, b;                        // a_u, b_v
  std::vector<Eigen::Vector3d> col_dir, row_dir;  // world R (a_u, 0, 1) and R (0, b_v, 0)
  std::vector<float> t, red, green, blue, gauss;  // one row
  std::vector<std::uint32_t> packed;              // one row of colours
  // Per row: the columns [lo, hi] where cast_analytic set a curved surface (lo > hi: none).
  std::vector<int> analytic_lo, analytic_hi;
  // Per pixel: the normal of the analytic hit that set its id (written only for those pixels).
  std::vector<std::array<float, 3>> normals;
};

CameraScratch& camera_scratch() {
  thread_local CameraScratch scratch;
  return scratch;
}

// Per-thread beam directions of the last scan: a scan from the same heading (the robot standing,
// talking or looking around) takes them instead of a sine and cosine per beam.
struct LaserScratch {
  double yaw_rad = std::numeric_limits<double>::quiet_NaN();
  double angle_min_rad = 0.0, angle_increment_rad = 0.0;
  std::vector<float> dir_x, dir_y;

  // The directions for this heading and beam layout (computed as the scan always did).
  void prepare(double yaw, const mapping::LaserScan& scan, std::size_t n_beams) {
    if (yaw == yaw_rad && scan.angle_min_rad == angle_min_rad &&
        scan.angle_increment_rad == angle_increment_rad && dir_x.size() == n_beams)
      return;
    yaw_rad = yaw;
    angle_min_rad = scan.angle_min_rad;
    angle_increment_rad = scan.angle_increment_rad;
    dir_x.resize(n_beams);
    dir_y.resize(n_beams);
    for (std::size_t i = 0; i < n_beams; ++i) {
      const double bearing = yaw + scan.bearing(i);
      dir_x[i] = static_cast<float>(std::cos(bearing));
      dir_y[i] = static_cast<float>(std::sin(bearing));
    }
  }
};

LaserScratch& laser_scratch() {
  thread_local LaserScratch scratch;
  return scratch;
}

}  // namespace

struct Renderer::Impl {
  CameraOptions camera;
  LaserOptions laser;
  // The laser's Embree scenes: the static geometry is built once (high quality); the person
  // lives in a scene of its own, rebuilt in microseconds by set_person.
  RTCDevice device = nullptr;
  RTCScene static_scene = nullptr;
  RTCScene person_scene = nullptr;
  RTCGeometry person_geometry = nullptr;
  // The camera's primitives. Surface ids: box b's face f is 6 b + f, then the static analytic
  // primitives, then the person's body and head.
  std::vector<RasterBox> boxes;
  std::vector<Surface> face_surfaces;
  // face_surfaces' shaded colours and labels, then "nothing hit" (black, label 0).
  std::vector<FaceShade> face_shades{FaceShade{}};
  std::vector<Analytic> static_analytic;  // spheres and cylinders of the static scene
  std::vector<Surface> analytic_surfaces;
  std::vector<Analytic> person_analytic;  // body cylinder and head sphere
  std::array<Surface, 2> person_surfaces;
  bool person_enabled = false;
  const detail::QuantileNormal* normal = nullptr;
  // Draw with the AVX2 build of the per-pixel kernels (same arithmetic, no FMA: the same bytes).
  bool avx2_kernels = false;

  ~Impl() {
    if (person_scene) rtcReleaseScene(person_scene);
    if (static_scene) rtcReleaseScene(static_scene);
    if (device) rtcReleaseDevice(device);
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

  void add_boxes(const std::vector<BoxPrimitive>& prims) {
    if (prims.empty()) return;
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) throw_embree(device, "rtcNewGeometry(triangle)");
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 8 * prims.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 12 * prims.size()));
    if (!vertices || !indices) throw_embree(device, "rtcSetNewGeometryBuffer");
    boxes.reserve(prims.size());
    face_surfaces.reserve(6 * prims.size());
    for (std::size_t b = 0; b < prims.size(); ++b) {
      const BoxPrimitive& box = prims[b];
      const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
      RasterBox raster;
      for (unsigned k = 0; k < 8; ++k) {
        const double lx = (k & 1u) ? box.half_extents.x() : -box.half_extents.x();
        const double ly = (k & 2u) ? box.half_extents.y() : -box.half_extents.y();
        const double lz = (k & 4u) ? box.half_extents.z() : -box.half_extents.z();
        raster.corners[k] = Eigen::Vector3d(box.center.x() + c * lx - s * ly,
                                            box.center.y() + s * lx + c * ly, box.center.z() + lz);
        float* v = vertices + 3 * (8 * b + k);
        for (int a = 0; a < 3; ++a) v[a] = static_cast<float>(raster.corners[k][a]);
      }
      for (int f = 0; f < 6; ++f) {
        // Two triangles per face for the laser: corners 0 1 2 and 0 2 3 in order around it.
        for (int half = 0; half < 2; ++half) {
          unsigned* tri = indices + 3 * (12 * b + 2 * f + half);
          const int* fc = kFaceCorners[f];
          tri[0] = static_cast<unsigned>(8 * b + fc[0]);
          tri[1] = static_cast<unsigned>(8 * b + fc[1 + half]);
          tri[2] = static_cast<unsigned>(8 * b + fc[2 + half]);
        }
        const double* ln = kFaceNormals[f];
        raster.normals[f] = Eigen::Vector3d(c * ln[0] - s * ln[1], s * ln[0] + c * ln[1], ln[2]);
        raster.offsets[f] = raster.normals[f].dot(raster.corners[kFaceCorners[f][0]]);
        Surface surf = surface_of(box.color, box.label);
        const float shade = lambert_shade(raster.normals[f].cast<float>());
        for (int ch = 0; ch < 3; ++ch) surf.shaded[ch] = surf.albedo[ch] * shade;
        face_surfaces.push_back(surf);
      }
      boxes.push_back(raster);
    }
    face_shades.clear();
    for (const Surface& f : face_surfaces) {
      face_shades.push_back({f.shaded[0], f.shaded[1], f.shaded[2], f.label});
    }
    face_shades.push_back(FaceShade{});
    rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(g);
    rtcAttachGeometry(static_scene, g);
    rtcReleaseGeometry(g);
  }

  void add_static_analytic(const ScenePrimitives& primitives) {
    for (const SpherePrimitive& s : primitives.spheres) {
      Analytic a;
      a.kind = Analytic::Kind::kSphere;
      a.cx = s.center.x();
      a.cy = s.center.y();
      a.cz = s.center.z();
      a.radius = s.radius_m;
      static_analytic.push_back(a);
      analytic_surfaces.push_back(surface_of(s.color, s.label));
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
      analytic_surfaces.push_back(surface_of(cyl.color, cyl.label));
    }
    if (static_analytic.empty()) return;
    RTCGeometry g = new_analytic_geometry(static_analytic);
    rtcCommitGeometry(g);
    rtcAttachGeometry(static_scene, g);
    rtcReleaseGeometry(g);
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

  void render(const Eigen::Isometry3d& world_T_camera, double timestamp_s, coseek::Rng& rng,
              perception::RgbdFrame& frame) const;
  // The per-pixel work of render(): rasterise, cast the curved surfaces, shade. Inlined into
  // draw_baseline (x86-64 baseline, SSE2) and draw_avx2 (kAvx2); render() picks one per CPU.
  template <bool kAvx2>
  __attribute__((always_inline)) inline void draw(const Eigen::Isometry3d& world_T_camera,
                                                  std::uint64_t noise_seed,
                                                  const RasterTarget& target, CameraScratch& s,
                                                  perception::RgbdFrame& frame) const;
  void draw_baseline(const Eigen::Isometry3d& world_T_camera, std::uint64_t noise_seed,
                     const RasterTarget& target, CameraScratch& s,
                     perception::RgbdFrame& frame) const;
#if COSEEK_RENDER_AVX2
  __attribute__((target("avx2"))) void draw_avx2(const Eigen::Isometry3d& world_T_camera,
                                                 std::uint64_t noise_seed,
                                                 const RasterTarget& target, CameraScratch& s,
                                                 perception::RgbdFrame& frame) const;
#endif
  __attribute__((always_inline)) inline void rasterize_boxes(
      const Eigen::Isometry3d& world_T_camera, const RasterTarget& target) const;
  __attribute__((always_inline)) inline void cast_analytic(const Analytic& a, std::uint32_t id,
                                                           const Eigen::Isometry3d& world_T_camera,
                                                           const RasterTarget& target,
                                                           CameraScratch& scratch) const;
  template <bool kAvx2>
  __attribute__((always_inline)) inline void shade(std::uint64_t noise_seed, CameraScratch& scratch,
                                                   perception::RgbdFrame& frame) const;
};

Renderer::Renderer(const ScenePrimitives& primitives, CameraOptions camera, LaserOptions laser)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.camera = camera;
  m.laser = laser;
  m.normal = &detail::QuantileNormal::instance();
#if COSEEK_RENDER_AVX2
  // COSEEK_RENDER_KERNELS=baseline keeps the baseline build (to compare the two: same output).
  __builtin_cpu_init();
  const char* kernels = std::getenv("COSEEK_RENDER_KERNELS");
  m.avx2_kernels =
      __builtin_cpu_supports("avx2") && !(kernels != nullptr && std::string(kernels) == "baseline");
#endif
  // One build thread: the static scene is built once and the person's (two primitives) at every
  // move, where a pool of build threads would only wake up and spin next to the caller's thread.
  m.device = rtcNewDevice("threads=1");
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
  const std::size_t n_ids = m.face_surfaces.size() + m.static_analytic.size() + 2;
  if (n_ids >= std::numeric_limits<std::uint32_t>::max()) {
    throw std::runtime_error("renderer: too many primitives");
  }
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

void Renderer::Impl::render(const Eigen::Isometry3d& world_T_camera, double timestamp_s,
                            coseek::Rng& rng, perception::RgbdFrame& frame) const {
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
  // One draw per frame seeds the noise of every pixel (see shade).
  const std::uint64_t noise_seed = camera.depth_noise ? rng() : 0;

  CameraScratch& s = camera_scratch();
  s.ids.resize(n_pixels);
  s.normals.resize(n_pixels);
  s.a.resize(width);
  s.b.resize(height);
  s.col_dir.resize(width);
  s.row_dir.resize(height);
  for (std::vector<float>* row : {&s.t, &s.red, &s.green, &s.blue, &s.gauss}) row->resize(width);
  s.analytic_lo.assign(height, width);
  s.analytic_hi.assign(height, -1);
  s.packed.resize(width);
  const Eigen::Matrix3d world_R_camera = world_T_camera.linear();
  for (int u = 0; u < width; ++u) {
    s.a[u] = static_cast<float>((u - k.cx) / k.fx);
    s.col_dir[u] = world_R_camera.col(2) + static_cast<double>(s.a[u]) * world_R_camera.col(0);
  }
  for (int v = 0; v < height; ++v) {
    s.b[v] = static_cast<float>((v - k.cy) / k.fy);
    s.row_dir[v] = static_cast<double>(s.b[v]) * world_R_camera.col(1);
  }
  // The depth image holds 1 / z while rasterising (0: nothing hit).
  std::fill(frame.depth_m.begin(), frame.depth_m.end(), 0.0f);
  RasterTarget target;
  target.width = width;
  target.height = height;
  target.fx = k.fx;
  target.fy = k.fy;
  target.cx = k.cx;
  target.cy = k.cy;
  target.a = s.a.data();
  target.b = s.b.data();
  target.inv_depth = frame.depth_m.data();
  target.ids = s.ids.data();
#if COSEEK_RENDER_AVX2
  if (avx2_kernels) {
    draw_avx2(world_T_camera, noise_seed, target, s, frame);
    return;
  }
#endif
  draw_baseline(world_T_camera, noise_seed, target, s, frame);
}

template <bool kAvx2>
void Renderer::Impl::draw(const Eigen::Isometry3d& world_T_camera, std::uint64_t noise_seed,
                          const RasterTarget& target, CameraScratch& s,
                          perception::RgbdFrame& frame) const {
  rasterize_boxes(world_T_camera, target);
  auto id = static_cast<std::uint32_t>(face_surfaces.size());
  for (const Analytic& a : static_analytic) cast_analytic(a, id++, world_T_camera, target, s);
  if (person_enabled) {
    for (const Analytic& a : person_analytic) cast_analytic(a, id++, world_T_camera, target, s);
  }
  shade<kAvx2>(noise_seed, s, frame);
}

void Renderer::Impl::draw_baseline(const Eigen::Isometry3d& world_T_camera,
                                   std::uint64_t noise_seed, const RasterTarget& target,
                                   CameraScratch& s, perception::RgbdFrame& frame) const {
  draw<false>(world_T_camera, noise_seed, target, s, frame);
}

#if COSEEK_RENDER_AVX2
void Renderer::Impl::draw_avx2(const Eigen::Isometry3d& world_T_camera, std::uint64_t noise_seed,
                               const RasterTarget& target, CameraScratch& s,
                               perception::RgbdFrame& frame) const {
  draw<true>(world_T_camera, noise_seed, target, s, frame);
}
#endif

void Renderer::Impl::rasterize_boxes(const Eigen::Isometry3d& world_T_camera,
                                     const RasterTarget& target) const {
  const perception::CameraIntrinsics& k = camera.intrinsics;
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  const Eigen::Matrix3d camera_R_world = camera_T_world.linear();
  const Eigen::Vector3d origin = world_T_camera.translation();
  const SidePlanes planes(k.width, k.height, k.fx, k.fy, k.cx, k.cy);
  std::array<Eigen::Vector3d, 8> corners;
  std::array<Eigen::Vector3d, 4> quad;
  std::array<Eigen::Vector3d, 8> poly;
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const RasterBox& box = boxes[b];
    // Skipped when all corners lie outside one plane of the frustum.
    unsigned outside_all = 0x1fu;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d& p = corners[c] = camera_T_world * box.corners[c];
      const unsigned outside = (p.z() < kNearM ? 1u : 0u) | (planes.outside(p) << 1);
      outside_all &= outside;
    }
    if (outside_all != 0u) continue;
    // The camera's signed distance outside each face plane; inside the box it sees the inner
    // faces.
    std::array<double, 6> side{};
    bool inside = true;
    for (int f = 0; f < 6; ++f) {
      side[f] = box.normals[f].dot(origin) - box.offsets[f];
      inside = inside && side[f] < 0.0;
    }
    for (int f = 0; f < 6; ++f) {
      if (inside ? side[f] > -kEdgeOnM : side[f] < kEdgeOnM) continue;
      for (int i = 0; i < 4; ++i) quad[i] = corners[kFaceCorners[f][i]];
      const int n = clip_near(quad.data(), 4, poly.data());
      if (n < 3) continue;
      // On the face n . x = d; the ray t r (camera frame) meets it at 1 / t = -(n_c . r) / side.
      const Eigen::Vector3d q = -(camera_R_world * box.normals[f]) / side[f];
      fill_polygon(target, poly.data(), n, q, static_cast<std::uint32_t>(6 * b + f));
    }
  }
}

void Renderer::Impl::cast_analytic(const Analytic& a, std::uint32_t id,
                                   const Eigen::Isometry3d& world_T_camera,
                                   const RasterTarget& target, CameraScratch& scratch) const {
  std::array<int, 4> rect{};
  const Eigen::Vector3d lo(a.cx - a.radius, a.cy - a.radius, a.bottom());
  const Eigen::Vector3d hi(a.cx + a.radius, a.cy + a.radius, a.top());
  if (!projected_rect(lo, hi, world_T_camera.inverse(), target, rect)) return;
  const Eigen::Vector3d o = world_T_camera.translation();
  // Every point of the primitive lies at least `clear` (m) from the camera (its bounding
  // sphere's nearest point): a pixel whose nearer surface is closer cannot see it.
  const double half_height = 0.5 * (a.top() - a.bottom());
  const double bound = a.kind == Analytic::Kind::kSphere
                           ? a.radius
                           : std::sqrt(a.radius * a.radius + half_height * half_height);
  const double clear =
      std::max(0.0, (Eigen::Vector3d(a.cx, a.cy, a.bottom() + half_height) - o).norm() - bound);
  const double clear2 = clear * clear * (1.0 - 1e-6);  // rounding margin: never skip a hit
  for (int v = rect[2]; v <= rect[3]; ++v) {
    const std::size_t p0 = static_cast<std::size_t>(v) * target.width;
    int& row_lo = scratch.analytic_lo[v];
    int& row_hi = scratch.analytic_hi[v];
    for (int u = rect[0]; u <= rect[1]; ++u) {
      const Eigen::Vector3d d = scratch.col_dir[u] + scratch.row_dir[v];
      const std::size_t p = p0 + static_cast<std::size_t>(u);
      const float inv = target.inv_depth[p];
      const double t_far = inv > 0.0f ? 1.0 / inv : kCameraFarM;
      if (t_far * t_far * d.squaredNorm() < clear2) continue;  // the ray's length to the surface
      double t = 0.0, nrm[3];
      if (intersect_analytic(a, o.x(), o.y(), o.z(), d.x(), d.y(), d.z(), 0.0, t_far, t, nrm) &&
          t > 0.0) {
        target.inv_depth[p] = static_cast<float>(1.0 / t);
        target.ids[p] = id;
        row_lo = std::min(row_lo, u);
        row_hi = std::max(row_hi, u);
        // What shade() needs: the same hit's normal, as intersect_analytic over [0, far] finds
        // it (the nearest hit is the same; none, so a zero normal, beyond the far limit).
        const bool near = t <= kCameraFarM;
        scratch.normals[p] = {near ? static_cast<float>(nrm[0]) : 0.0f,
                              near ? static_cast<float>(nrm[1]) : 0.0f,
                              near ? static_cast<float>(nrm[2]) : 0.0f};
      }
    }
  }
}

template <bool kAvx2>
void Renderer::Impl::shade(std::uint64_t noise_seed, CameraScratch& scratch,
                           perception::RgbdFrame& frame) const {
  const perception::CameraIntrinsics& k = camera.intrinsics;
  const int width = k.width, height = k.height;
  const float min_depth = static_cast<float>(k.min_depth_m);
  const float max_depth = static_cast<float>(k.max_depth_m);
  // Kinect axial noise sigma(z) = a + b (z - c)^2.
  const bool noise = camera.depth_noise;
  const float noise_a = static_cast<float>(camera.noise_a_m);
  const float noise_b = static_cast<float>(camera.noise_b_per_m);
  const float noise_c = static_cast<float>(camera.noise_c_m);
  const float* const levels = normal->levels();
  const auto n_faces = static_cast<std::uint32_t>(face_surfaces.size());
  const std::size_t n_static = static_analytic.size();
  const FaceShade* const faces = face_shades.data();
  const std::size_t groups = (static_cast<std::size_t>(width) + 3) / 4;
  float* const t = scratch.t.data();
  float* const red = scratch.red.data();
  float* const green = scratch.green.data();
  float* const blue = scratch.blue.data();
  float* const gauss = scratch.gauss.data();
  std::uint32_t* const packed = scratch.packed.data();
  for (int v = 0; v < height; ++v) {
    const std::size_t p0 = static_cast<std::size_t>(v) * width;
    float* const depth = frame.depth_m.data() + p0;  // holds 1 / z until overwritten below
    const std::uint32_t* const ids = scratch.ids.data() + p0;
    std::uint16_t* const labels = frame.labels.data() + p0;
    std::uint8_t* const rgb = frame.rgb.data() + 3 * p0;
    // The shaded colour of the curved surface at pixel u of this row (only in the columns
    // cast_analytic drew on): the normal its hit left there, Lambertian with the normal turned
    // towards the camera.
    auto curved = [&](int u, std::uint32_t id, float colour[3]) -> Label {
      const std::size_t i = id - n_faces;
      const Surface& s = i < n_static ? analytic_surfaces[i] : person_surfaces[i - n_static];
      const Eigen::Vector3d d = scratch.col_dir[u] + scratch.row_dir[v];
      const std::array<float, 3>& nrm = scratch.normals[p0 + static_cast<std::size_t>(u)];
      Eigen::Vector3f n(nrm[0], nrm[1], nrm[2]);
      const Eigen::Vector3f df = d.cast<float>();
      const float norm = n.norm();
      n = norm > 0.0f ? Eigen::Vector3f(n / norm) : Eigen::Vector3f(-df.normalized());
      if (n.dot(df) > 0.0f) n = -n;
      const float shade = lambert_shade(n);
      for (int ch = 0; ch < 3; ++ch) colour[ch] = s.albedo[ch] * shade;
      return s.label;
    };
    if constexpr (kAvx2) {
#if COSEEK_RENDER_AVX2
      // Box faces and empty pixels in one pass, then the curved surfaces written over.
      shade_faces_row_avx2(depth, ids, width, n_faces, faces, t, rgb, labels);
      for (int u = scratch.analytic_lo[v], last = scratch.analytic_hi[v]; u <= last; ++u) {
        const std::uint32_t id = ids[u];
        if (!(depth[u] > 0.0f) || id < n_faces) continue;
        float colour[3];
        labels[u] = curved(u, id, colour);
        const std::uint32_t c = pack_colour(colour[0], colour[1], colour[2], t[u]);
        for (int ch = 0; ch < 3; ++ch) rgb[3 * u + ch] = static_cast<std::uint8_t>(c >> (8 * ch));
      }
#endif
    } else {
      // Surface and colour of each pixel as if it showed a box face or nothing (black, label 0,
      // no depth): one lookup without branches.
      for (int u = 0; u < width; ++u) {
        const std::uint32_t id = ids[u];
        const std::uint32_t f = ((depth[u] > 0.0f) & (id < n_faces)) ? id : n_faces;
        red[u] = faces[f].red;
        green[u] = faces[f].green;
        blue[u] = faces[f].blue;
        labels[u] = static_cast<Label>(faces[f].label);
      }
      for (int u = scratch.analytic_lo[v], last = scratch.analytic_hi[v]; u <= last; ++u) {
        const std::uint32_t id = ids[u];
        if (!(depth[u] > 0.0f) || id < n_faces) continue;
        float colour[3];
        labels[u] = curved(u, id, colour);
        red[u] = colour[0];
        green[u] = colour[1];
        blue[u] = colour[2];
      }
      // Depth (the ray parameter, 0 where nothing is hit) and the shaded colour with falloff,
      // packed as R | G << 8 | B << 16. This and the depth loops below are branch-free (selects
      // as products with 0 / 1) so that the compiler vectorises them.
      for (int u = 0; u < width; ++u) {
        const float inv = depth[u];
        const float hit = static_cast<float>(inv > 0.0f);
        const float tu = hit / (inv + (1.0f - hit));
        t[u] = tu;
        packed[u] = pack_colour(red[u], green[u], blue[u], tu);
      }
      // Three bytes per pixel: eight pixels as three 8-byte words (little-endian: R first), the
      // rest byte by byte.
      int u = 0;
      for (; u + 8 <= width; u += 8) {
        const std::uint32_t* const c = packed + u;
        const std::uint64_t w0 =
            std::uint64_t{c[0]} | (std::uint64_t{c[1]} << 24) | (std::uint64_t{c[2]} << 48);
        const std::uint64_t w1 = (std::uint64_t{c[2]} >> 16) | (std::uint64_t{c[3]} << 8) |
                                 (std::uint64_t{c[4]} << 32) | (std::uint64_t{c[5]} << 56);
        const std::uint64_t w2 =
            (std::uint64_t{c[5]} >> 8) | (std::uint64_t{c[6]} << 16) | (std::uint64_t{c[7]} << 40);
        std::memcpy(rgb + 3 * u, &w0, 8);
        std::memcpy(rgb + 3 * u + 8, &w1, 8);
        std::memcpy(rgb + 3 * u + 16, &w2, 8);
      }
      for (; u < width; ++u) {
        for (int ch = 0; ch < 3; ++ch)
          rgb[3 * u + ch] = static_cast<std::uint8_t>(packed[u] >> (8 * ch));
      }
    }
    if (!noise) {
      for (int x = 0; x < width; ++x) {
        depth[x] = t[x] * static_cast<float>((t[x] >= min_depth) & (t[x] <= max_depth));
      }
      continue;
    }
    // Counter-based noise: pixel u of row v takes the 12-bit field u % 4 of
    // mix64(noise_seed + v * groups + u / 4), so every pixel's sample depends only on the frame's
    // seed and the pixel, not on the order pixels are visited.
    if constexpr (kAvx2) {
#if COSEEK_RENDER_AVX2
      noisy_depth_row_avx2(t, width, noise_seed + static_cast<std::uint64_t>(v) * groups, levels,
                           min_depth, max_depth, noise_a, noise_b, noise_c, depth);
#endif
      continue;
    }
    for (std::size_t g = 0; g < groups; ++g) {
      const std::uint64_t bits =
          coseek::mix64(noise_seed + static_cast<std::uint64_t>(v) * groups + g);
      const std::size_t u0 = 4 * g;
      const std::size_t n = std::min<std::size_t>(4, width - u0);
      for (std::size_t j = 0; j < n; ++j) {
        gauss[u0 + j] = levels[(bits >> (detail::QuantileNormal::kBits * j)) &
                               (detail::QuantileNormal::kLevels - 1)];
      }
    }
    for (int x = 0; x < width; ++x) {
      const float z = t[x] * static_cast<float>((t[x] >= min_depth) & (t[x] <= max_depth));
      const float dz = z - noise_c;
      const float noisy = z + (noise_a + noise_b * dz * dz) * gauss[x];
      // A reading pushed outside [min, max] by the noise becomes invalid.
      depth[x] =
          noisy * static_cast<float>((z != 0.0f) & (noisy >= min_depth) & (noisy <= max_depth));
    }
  }
}

perception::RgbdFrame Renderer::render_rgbd(const Eigen::Isometry3d& world_T_camera,
                                            double timestamp_s, coseek::Rng& rng) const {
  perception::RgbdFrame frame;
  impl_->render(world_T_camera, timestamp_s, rng, frame);
  return frame;
}

void Renderer::render_rgbd(const Eigen::Isometry3d& world_T_camera, double timestamp_s,
                           coseek::Rng& rng, perception::RgbdFrame& frame) const {
  impl_->render(world_T_camera, timestamp_s, rng, frame);
}

mapping::LaserScan Renderer::scan(const geometry::Pose2& world_T_laser, double timestamp_s,
                                  coseek::Rng& rng) const {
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
  LaserScratch& beams = laser_scratch();
  beams.prepare(world_T_laser.yaw, out, n_beams);
  for (std::size_t first = 0; first < n_beams; first += 16) {
    for (std::size_t j = 0; j < 16; ++j) {
      const std::size_t i = first + j;
      valid[j] = i < n_beams ? -1 : 0;
      const std::size_t beam = std::min(i, n_beams - 1);
      packet.ray.org_x[j] = static_cast<float>(world_T_laser.x);
      packet.ray.org_y[j] = static_cast<float>(world_T_laser.y);
      packet.ray.org_z[j] = static_cast<float>(o.height_m);
      packet.ray.dir_x[j] = beams.dir_x[beam];
      packet.ray.dir_y[j] = beams.dir_y[beam];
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
      const double noisy = r + o.sigma_m * coseek::standard_normal(rng);
      r = static_cast<float>(std::clamp(noisy, o.range_min_m, o.range_max_m));
    }
  }
  return out;
}

const CameraOptions& Renderer::camera_options() const { return impl_->camera; }
const LaserOptions& Renderer::laser_options() const { return impl_->laser; }

}  // namespace coseek::sim
