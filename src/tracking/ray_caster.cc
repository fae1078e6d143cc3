#include "tracking/ray_caster.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>
#include <utility>
#include <variant>

#include "core/error.h"
#include "tracking/embree_device.h"

namespace loupe::tracking {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kPacket = 16;
constexpr int kTile = 4;  // 4 x 4 pixels = one packet
// Embree casts in float and takes a ray only when every origin and direction component is within
// about +-1.8e18 (its FLT_LARGE); Debian's build asserts on any other ray and aborts the process
// (`loupe raycast --pixels 1e25,0` did). A segment must start within this range (mm).
constexpr double kEmbreeRangeMm = 1e18;

// A ray ready for Embree: its origin moved to the start of the wanted segment (Embree needs
// tnear >= 0 and casts in float, so the segment starts at 0 and keeps its offset in double).
struct Segment {
  Eigen::Vector3d origin{0, 0, 0};     // world, at distance `offset` along the caller's ray
  Eigen::Vector3d direction{0, 0, 1};  // world, unit
  double offset = 0;                   // distance of `origin` from the caller's ray origin
  double length = 0;                   // the segment's length (may be infinite)
};

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// False for NaN too.
bool within_embree_range(const Eigen::Vector3d& v) { return (v.array().abs() <= kEmbreeRangeMm).all(); }

std::string format_vector(const Eigen::Vector3d& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) + ")";
}

Segment segment_of(const Ray& ray, double t_min, double t_max) {
  Segment s;
  s.origin = ray.origin + t_min * ray.direction;
  s.direction = ray.direction;
  s.offset = t_min;
  s.length = t_max - t_min;
  return s;
}

void check_ray(const Ray& ray, double t_min, double t_max, const std::string& who) {
  if (!finite(ray.origin) || !finite(ray.direction)) {
    throw Error("ray caster: " + who + " is not finite: origin " + format_vector(ray.origin) +
                ", direction " + format_vector(ray.direction));
  }
  if (std::abs(ray.direction.norm() - 1.0) > 1e-6) {
    throw Error("ray caster: " + who + ": the direction " + format_vector(ray.direction) +
                " is not a unit vector");
  }
  if (!std::isfinite(t_min) || std::isnan(t_max) || !(t_max >= t_min)) {
    throw Error("ray caster: " + who + ": bad distance range [" + std::to_string(t_min) + ", " +
                std::to_string(t_max) + "] (t_min must be finite and t_max >= t_min)");
  }
  const Eigen::Vector3d start = ray.origin + t_min * ray.direction;
  if (!within_embree_range(start)) {
    throw Error("ray caster: " + who + " starts at " + format_vector(start) +
                ", beyond the ray caster's range (+-1e18 mm)");
  }
}

// The viewing rays of one camera, clipped to its depth range. Equal to Camera::unproject (same
// formulas), with world_from_cam computed once instead of per pixel.
class CameraRays {
 public:
  explicit CameraRays(const Camera& camera)
      : camera_(camera), world_from_cam_(camera.cam_from_world.inverse()) {
    camera.validate();
    R_ = world_from_cam_.linear();
    centre_ = world_from_cam_.translation();
  }

  Segment segment(const Eigen::Vector2d& pixel) const {
    Segment s;
    if (camera_.is_pinhole()) {
      const Eigen::Vector3d d_cam = camera_.pinhole().unproject(pixel);
      s.direction = R_ * d_cam;
      s.offset = camera_.near_mm / d_cam.z();
      s.length = camera_.far_mm / d_cam.z() - s.offset;
      s.origin = centre_ + s.offset * s.direction;
    } else {
      const Eigen::Vector3d p_cam = camera_.telecentric().unproject(pixel);
      s.direction = R_.col(2).normalized();
      s.offset = camera_.near_mm;
      s.length = camera_.far_mm - camera_.near_mm;
      s.origin = world_from_cam_ * p_cam + s.offset * s.direction;
    }
    return s;
  }

 private:
  const Camera& camera_;
  Eigen::Isometry3d world_from_cam_;
  Eigen::Matrix3d R_;
  Eigen::Vector3d centre_;
};

void check_pixel(const Eigen::Vector2d& pixel, std::size_t index) {
  if (!pixel.allFinite()) {
    throw Error("ray caster: pixel " + std::to_string(index) + " (" + std::to_string(pixel.x()) + ", " +
                std::to_string(pixel.y()) + ") is not finite");
  }
}

// A pixel whose viewing ray starts beyond Embree's range (one far outside the image, where the
// ray meets the near plane very far out) is refused with its index.
void check_pixel_ray(const CameraRays& rays, const Eigen::Vector2d& pixel, std::size_t index,
                     const char* what = "pixel") {
  const Segment s = rays.segment(pixel);
  if (!within_embree_range(s.origin) || std::isnan(s.length)) {
    std::ostringstream m;
    m << "ray caster: " << what << " " << index << " (" << pixel.x() << ", " << pixel.y()
      << ") lies too far outside the image: its viewing ray starts beyond the ray caster's range (+-1e18 mm)";
    throw Error(m.str());
  }
}

void check_rigid(const Eigen::Isometry3d& pose, const std::string& who) {
  const Eigen::Matrix3d R = pose.linear();
  if (!pose.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      R.determinant() < 0) {
    throw Error("ray caster: " + who + ": world_from_model is not a rigid transform");
  }
}

// Runs body(begin, end) over [0, count) split into `threads` chunks whose sizes are multiples of
// `grain` (packets stay whole), on the calling thread when threads == 1.
template <typename Body>
void parallel_chunks(std::size_t count, int threads, std::size_t grain, const Body& body) {
  const std::size_t units = (count + grain - 1) / grain;
  const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), units);
  if (workers <= 1) {
    body(std::size_t{0}, count);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(workers);
  const std::size_t per = (units + workers - 1) / workers;
  for (std::size_t w = 0; w < workers; ++w) {
    const std::size_t begin = std::min(count, w * per * grain);
    const std::size_t end = std::min(count, (w + 1) * per * grain);
    if (begin >= end) break;
    pool.emplace_back([&body, begin, end] { body(begin, end); });
  }
  for (auto& t : pool) t.join();
}

}  // namespace

void BatchOptions::check() const {
  if (threads < 1) throw Error("ray caster: BatchOptions.threads must be >= 1 (got " + std::to_string(threads) + ")");
}

void VisibilityOptions::check() const {
  if (!(epsilon_mm >= 0) || !std::isfinite(epsilon_mm)) {
    throw Error("ray caster: VisibilityOptions.epsilon_mm must be finite and >= 0 (got " +
                std::to_string(epsilon_mm) + ")");
  }
}

struct RayCaster::Impl {
  struct Entry {
    std::string name;
    std::shared_ptr<const Model> model;
    Eigen::Isometry3d world_from_model = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d model_from_world = Eigen::Isometry3d::Identity();
    bool visible = true;
    RTCScene scene = nullptr;        // the model's parts, in model coordinates
    RTCGeometry instance = nullptr;  // the model placed in the top-level scene
  };

  RayCasterOptions options;
  EmbreeDevice device;  // declared first: released last
  RTCScene top = nullptr;
  std::vector<Entry> entries;

  Impl(const std::vector<SceneModel>& models, const RayCasterOptions& opts)
      : options(opts), device(opts.embree_config) {
    // A throwing constructor gets no destructor call: release what was made before rethrowing,
    // or the scenes, and the device they hold a reference to, leak (a model without a mesh did).
    try {
      top = rtcNewScene(device.get());
      device.check("creating the top-level scene");
      rtcSetSceneFlags(top, RTC_SCENE_FLAG_DYNAMIC);
      rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
      entries.reserve(models.size());
      for (std::size_t i = 0; i < models.size(); ++i) add_model(models[i], static_cast<unsigned>(i));
      commit();
    } catch (...) {
      release();
      throw;
    }
  }

  ~Impl() { release(); }

  void release() {
    for (auto& e : entries) {
      if (e.instance != nullptr) rtcReleaseGeometry(e.instance);
      if (e.scene != nullptr) rtcReleaseScene(e.scene);
      e.instance = nullptr;
      e.scene = nullptr;
    }
    if (top != nullptr) rtcReleaseScene(top);
    top = nullptr;
  }

  void add_model(const SceneModel& sm, unsigned id) {
    const std::string who = "model '" + sm.name + "'";
    if (!sm.model) throw Error("ray caster: " + who + " has no mesh");
    try {
      sm.model->validate();
    } catch (const std::exception& e) {
      throw with_context("ray caster: " + who, e);
    }
    check_rigid(sm.world_from_model, who);
    Entry& e = entries.emplace_back();
    e.name = sm.name;
    e.model = sm.model;
    e.visible = sm.visible;
    e.scene = rtcNewScene(device.get());
    device.check(who + ": creating its scene");
    rtcSetSceneBuildQuality(e.scene, RTC_BUILD_QUALITY_HIGH);
    for (std::size_t p = 0; p < sm.model->parts.size(); ++p) {
      const Part& part = sm.model->parts[p];
      if (part.triangle_count() == 0) continue;
      const std::string part_who = who + " part '" + part.name + "'";
      RTCGeometry g = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
      device.check(part_who + ": creating its geometry");
      auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
          g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), part.positions.size()));
      auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
          g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), part.triangle_count()));
      if (vertices == nullptr || indices == nullptr) {
        rtcReleaseGeometry(g);
        device.check(part_who + ": allocating its buffers");
        throw Error("ray caster: " + part_who + ": Embree could not allocate its buffers");
      }
      for (std::size_t k = 0; k < part.positions.size(); ++k) {
        vertices[3 * k + 0] = part.positions[k].x();
        vertices[3 * k + 1] = part.positions[k].y();
        vertices[3 * k + 2] = part.positions[k].z();
      }
      std::copy(part.indices.begin(), part.indices.end(), indices);
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(e.scene, g, static_cast<unsigned>(p));
      rtcReleaseGeometry(g);  // the scene holds it
      device.check(part_who + ": building its geometry");
    }
    rtcCommitScene(e.scene);
    device.check(who + ": building its BVH");
    e.instance = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(e.instance, e.scene);
    set_transform(e, sm.world_from_model);
    if (!e.visible) rtcDisableGeometry(e.instance);
    rtcAttachGeometryByID(top, e.instance, id);
    device.check(who + ": placing its instance");
  }

  void set_transform(Entry& e, const Eigen::Isometry3d& world_from_model) {
    e.world_from_model = world_from_model;
    e.model_from_world = world_from_model.inverse();
    const Eigen::Matrix<float, 3, 4> xfm = world_from_model.matrix().topRows<3>().cast<float>();
    rtcSetGeometryTransform(e.instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm.data());
    rtcCommitGeometry(e.instance);
  }

  void set_visible(Entry& e, bool visible) {
    if (visible == e.visible) return;
    e.visible = visible;
    if (visible) {
      rtcEnableGeometry(e.instance);
    } else {
      rtcDisableGeometry(e.instance);
    }
    rtcCommitGeometry(e.instance);
  }

  void commit() {
    rtcCommitScene(top);
    device.check("committing the top-level scene");
  }

  const Entry& entry(int model) const {
    if (model < 0 || static_cast<std::size_t>(model) >= entries.size()) {
      throw Error("ray caster: no model with index " + std::to_string(model) + " (it has " +
                  std::to_string(entries.size()) + ")");
    }
    return entries[static_cast<std::size_t>(model)];
  }
  Entry& entry(int model) { return const_cast<Entry&>(std::as_const(*this).entry(model)); }

  // The full hit from Embree's ids and float distance along a segment.
  RayHit make_hit(const Segment& s, unsigned inst_id, unsigned geom_id, unsigned prim_id, float tfar) const {
    RayHit h;
    h.hit = true;
    h.model = static_cast<int>(inst_id);
    h.part = static_cast<int>(geom_id);
    h.triangle = static_cast<int>(prim_id);
    const Entry& e = entries[inst_id];
    const Part& part = e.model->parts[geom_id];
    const std::uint32_t* tri = &part.indices[3 * static_cast<std::size_t>(prim_id)];
    const Eigen::Vector3d v0 = part.positions[tri[0]].cast<double>();
    const Eigen::Vector3d v1 = part.positions[tri[1]].cast<double>();
    const Eigen::Vector3d v2 = part.positions[tri[2]].cast<double>();
    const Eigen::Vector3d n = (v1 - v0).cross(v2 - v0);
    const double n_norm = n.norm();
    h.normal_model = n_norm > 0 ? Eigen::Vector3d(n / n_norm) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d o_m = e.model_from_world * s.origin;
    const Eigen::Vector3d d_m = e.model_from_world.linear() * s.direction;
    double t = tfar;
    if (options.refine_in_double && n_norm > 0) {
      const double denom = d_m.dot(h.normal_model);
      if (std::abs(denom) > 1e-12) {
        const double t_plane = (v0 - o_m).dot(h.normal_model) / denom;
        if (std::isfinite(t_plane)) t = t_plane;
      }
    }
    h.point_model = o_m + t * d_m;
    h.point_world = e.world_from_model * h.point_model;
    h.normal_world = e.world_from_model.linear() * h.normal_model;
    h.distance_mm = s.offset + t;
    return h;
  }

  static void fill_ray(RTCRay& r, const Segment& s) {
    r.org_x = static_cast<float>(s.origin.x());
    r.org_y = static_cast<float>(s.origin.y());
    r.org_z = static_cast<float>(s.origin.z());
    r.tnear = 0.0f;
    r.dir_x = static_cast<float>(s.direction.x());
    r.dir_y = static_cast<float>(s.direction.y());
    r.dir_z = static_cast<float>(s.direction.z());
    r.time = 0.0f;
    r.tfar = static_cast<float>(s.length);
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
  }

  // A segment Embree cannot take (see kEmbreeRangeMm) hits nothing; the public calls refuse such
  // input first, naming it.
  static bool castable(const Segment& s) { return s.length >= 0 && within_embree_range(s.origin); }

  RayHit cast_one(const Segment& s) const {
    if (!castable(s)) return {};
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    fill_ray(rh.ray, s);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(top, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return {};
    return make_hit(s, rh.hit.instID[0], rh.hit.geomID, rh.hit.primID, rh.ray.tfar);
  }

  // Up to 16 segments in one packet; out[k] for segments[k] (k < count). A partial packet is cast
  // ray by ray (see the note on rtcOccluded16 in visible()).
  void cast_packet(const Segment* segments, int count, RayHit* const* out) const {
    if (count < kPacket) {
      for (int k = 0; k < count; ++k) *out[k] = cast_one(segments[k]);
      return;
    }
    alignas(64) int valid[kPacket];
    alignas(64) RTCRayHit16 p;
    for (int k = 0; k < kPacket; ++k) {
      const bool use = k < count && castable(segments[k]);
      valid[k] = use ? -1 : 0;
      p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      const Segment& s = segments[use ? k : 0];
      p.ray.org_x[k] = static_cast<float>(s.origin.x());
      p.ray.org_y[k] = static_cast<float>(s.origin.y());
      p.ray.org_z[k] = static_cast<float>(s.origin.z());
      p.ray.tnear[k] = 0.0f;
      p.ray.dir_x[k] = static_cast<float>(s.direction.x());
      p.ray.dir_y[k] = static_cast<float>(s.direction.y());
      p.ray.dir_z[k] = static_cast<float>(s.direction.z());
      p.ray.time[k] = 0.0f;
      p.ray.tfar[k] = use ? static_cast<float>(s.length) : 0.0f;
      p.ray.mask[k] = 0xFFFFFFFFu;
      p.ray.id[k] = static_cast<unsigned>(k);
      p.ray.flags[k] = 0;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect16(valid, top, &context, &p);
    for (int k = 0; k < count; ++k) {
      if (valid[k] == 0 || p.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        *out[k] = RayHit{};
      } else {
        *out[k] = make_hit(segments[k], p.hit.instID[0][k], p.hit.geomID[k], p.hit.primID[k], p.ray.tfar[k]);
      }
    }
  }

  // Casts segments [begin, end) of a list into hits[begin, end).
  template <typename SegmentAt>
  void cast_range(std::size_t begin, std::size_t end, const SegmentAt& segment_at, bool packets,
                  std::vector<RayHit>& hits) const {
    if (!packets) {
      for (std::size_t i = begin; i < end; ++i) hits[i] = cast_one(segment_at(i));
      return;
    }
    Segment segments[kPacket];
    RayHit* out[kPacket];
    for (std::size_t i = begin; i < end; i += kPacket) {
      const int count = static_cast<int>(std::min<std::size_t>(kPacket, end - i));
      for (int k = 0; k < count; ++k) {
        segments[k] = segment_at(i + k);
        out[k] = &hits[i + k];
      }
      cast_packet(segments, count, out);
    }
  }
};

RayCaster::RayCaster(const Scene& scene, const RayCasterOptions& options) : RayCaster(scene.models, options) {}

RayCaster::RayCaster(const std::vector<SceneModel>& models, const RayCasterOptions& options) {
  options.check();
  impl_ = std::make_unique<Impl>(models, options);
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

int RayCaster::model_count() const { return static_cast<int>(impl_->entries.size()); }

const std::string& RayCaster::model_name(int model) const { return impl_->entry(model).name; }

const std::string& RayCaster::part_name(int model, int part) const {
  const Impl::Entry& e = impl_->entry(model);
  if (part < 0 || static_cast<std::size_t>(part) >= e.model->parts.size()) {
    throw Error("ray caster: model '" + e.name + "' has no part with index " + std::to_string(part));
  }
  return e.model->parts[static_cast<std::size_t>(part)].name;
}

int RayCaster::model_index(const std::string& name) const {
  std::string list;
  for (std::size_t i = 0; i < impl_->entries.size(); ++i) {
    if (impl_->entries[i].name == name) return static_cast<int>(i);
    list += (list.empty() ? "" : ", ") + impl_->entries[i].name;
  }
  throw Error("ray caster: no model named '" + name + "' (available: " + list + ")");
}

const Model& RayCaster::model(int model) const { return *impl_->entry(model).model; }

const Eigen::Isometry3d& RayCaster::world_from_model(int model) const {
  return impl_->entry(model).world_from_model;
}

void RayCaster::set_world_from_model(int model, const Eigen::Isometry3d& world_from_model) {
  Impl::Entry& e = impl_->entry(model);
  check_rigid(world_from_model, "model '" + e.name + "'");
  impl_->set_transform(e, world_from_model);
  impl_->commit();
}

void RayCaster::update_from(const Scene& scene) {
  for (auto& e : impl_->entries) {
    const SceneModel& sm = scene.model(e.name);
    check_rigid(sm.world_from_model, "model '" + e.name + "'");
  }
  for (auto& e : impl_->entries) {
    const SceneModel& sm = scene.model(e.name);
    impl_->set_transform(e, sm.world_from_model);
    impl_->set_visible(e, sm.visible);
  }
  impl_->commit();
}

bool RayCaster::is_visible(int model) const { return impl_->entry(model).visible; }

void RayCaster::set_visible(int model, bool visible) {
  impl_->set_visible(impl_->entry(model), visible);
  impl_->commit();
}

RayHit RayCaster::cast(const Ray& ray, double t_min, double t_max) const {
  check_ray(ray, t_min, t_max, "ray");
  RayHit h = impl_->cast_one(segment_of(ray, t_min, t_max));
  impl_->device.check("casting a ray");
  return h;
}

RayHit RayCaster::cast_pixel(const Camera& camera, const Eigen::Vector2d& pixel) const {
  check_pixel(pixel, 0);
  const CameraRays rays(camera);
  check_pixel_ray(rays, pixel, 0);
  RayHit h = impl_->cast_one(rays.segment(pixel));
  impl_->device.check("casting a pixel of camera '" + camera.name + "'");
  return h;
}

std::vector<RayHit> RayCaster::cast_pixels(const Camera& camera, std::span<const Eigen::Vector2d> pixels,
                                           const BatchOptions& options) const {
  options.check();
  for (std::size_t i = 0; i < pixels.size(); ++i) check_pixel(pixels[i], i);
  const CameraRays rays(camera);
  for (std::size_t i = 0; i < pixels.size(); ++i) check_pixel_ray(rays, pixels[i], i);
  std::vector<RayHit> hits(pixels.size());
  parallel_chunks(pixels.size(), options.threads, kPacket, [&](std::size_t begin, std::size_t end) {
    impl_->cast_range(begin, end, [&](std::size_t i) { return rays.segment(pixels[i]); }, options.packets, hits);
  });
  impl_->device.check("casting pixels of camera '" + camera.name + "'");
  return hits;
}

std::vector<RayHit> RayCaster::cast_grid(const Camera& camera, const PixelGrid& grid,
                                         const BatchOptions& options) const {
  options.check();
  if (grid.columns < 0 || grid.rows < 0 || !(grid.step > 0) || !std::isfinite(grid.u0) ||
      !std::isfinite(grid.v0) || !std::isfinite(grid.step)) {
    throw Error("ray caster: bad pixel grid (" + std::to_string(grid.columns) + " x " +
                std::to_string(grid.rows) + ", step " + std::to_string(grid.step) + ")");
  }
  const CameraRays rays(camera);
  // The corners, whose rays start furthest out, are refused by name; any other ray beyond the range
  // hits nothing.
  if (grid.columns > 0 && grid.rows > 0) {
    const double u1 = grid.u0 + (grid.columns - 1) * grid.step, v1 = grid.v0 + (grid.rows - 1) * grid.step;
    const Eigen::Vector2d corners[] = {{grid.u0, grid.v0}, {u1, grid.v0}, {grid.u0, v1}, {u1, v1}};
    for (std::size_t c = 0; c < 4; ++c) check_pixel_ray(rays, corners[c], c, "the grid's corner");
  }
  const std::size_t cols = static_cast<std::size_t>(grid.columns);
  const std::size_t tile_cols = (cols + kTile - 1) / kTile;
  const std::size_t tile_rows = (static_cast<std::size_t>(grid.rows) + kTile - 1) / kTile;
  std::vector<RayHit> hits(cols * static_cast<std::size_t>(grid.rows));
  // Work unit: one row of tiles.
  parallel_chunks(tile_rows, options.threads, 1, [&](std::size_t row_begin, std::size_t row_end) {
    Segment segments[kPacket];
    RayHit* out[kPacket];
    for (std::size_t tr = row_begin; tr < row_end; ++tr) {
      for (std::size_t tc = 0; tc < tile_cols; ++tc) {
        int count = 0;
        for (int dj = 0; dj < kTile; ++dj) {
          const std::size_t j = tr * kTile + static_cast<std::size_t>(dj);
          if (j >= static_cast<std::size_t>(grid.rows)) break;
          for (int di = 0; di < kTile; ++di) {
            const std::size_t i = tc * kTile + static_cast<std::size_t>(di);
            if (i >= cols) break;
            const Eigen::Vector2d pixel(grid.u0 + static_cast<double>(i) * grid.step,
                                        grid.v0 + static_cast<double>(j) * grid.step);
            segments[count] = rays.segment(pixel);
            out[count] = &hits[j * cols + i];
            ++count;
          }
        }
        if (options.packets) {
          impl_->cast_packet(segments, count, out);
        } else {
          for (int k = 0; k < count; ++k) *out[k] = impl_->cast_one(segments[k]);
        }
      }
    }
  });
  impl_->device.check("casting a pixel grid of camera '" + camera.name + "'");
  return hits;
}

std::vector<RayHit> RayCaster::cast_rays(std::span<const Ray> rays, double t_min, double t_max,
                                         const BatchOptions& options) const {
  options.check();
  for (std::size_t i = 0; i < rays.size(); ++i) check_ray(rays[i], t_min, t_max, "ray " + std::to_string(i));
  std::vector<RayHit> hits(rays.size());
  parallel_chunks(rays.size(), options.threads, kPacket, [&](std::size_t begin, std::size_t end) {
    impl_->cast_range(begin, end, [&](std::size_t i) { return segment_of(rays[i], t_min, t_max); },
                      options.packets, hits);
  });
  impl_->device.check("casting rays");
  return hits;
}

void RayCaster::visible(const Camera& camera, std::span<const Eigen::Vector3d> points_world,
                        std::span<std::uint8_t> out, const VisibilityOptions& options) const {
  options.check();
  camera.validate();
  if (out.size() != points_world.size()) {
    throw Error("ray caster: visibility needs one output per point (" + std::to_string(points_world.size()) +
                " points, " + std::to_string(out.size()) + " outputs)");
  }
  for (std::size_t i = 0; i < points_world.size(); ++i) {
    if (!finite(points_world[i])) {
      throw Error("ray caster: point " + std::to_string(i) + " " + format_vector(points_world[i]) +
                  " is not finite");
    }
    if (!within_embree_range(points_world[i])) {
      throw Error("ray caster: point " + std::to_string(i) + " " + format_vector(points_world[i]) +
                  " is beyond the ray caster's range (+-1e18 mm)");
    }
  }
  const Eigen::Isometry3d world_from_cam = camera.cam_from_world.inverse();
  const Eigen::Vector3d centre = world_from_cam.translation();
  const Eigen::Vector3d towards_camera = -world_from_cam.linear().col(2).normalized();
  const float epsilon = static_cast<float>(options.epsilon_mm);

  alignas(64) int valid[kPacket];
  alignas(64) RTCRay16 p;
  std::size_t lane_point[kPacket];
  // Every lane holds a finite ray, also those left invalid in a partial packet. (Embree 3.13.5 was
  // once thought to spin on garbage in an invalid lane; 14 M such packets did not, 2026-12-24.)
  for (int k = 0; k < kPacket; ++k) {
    valid[k] = 0;
    p.org_x[k] = p.org_y[k] = p.org_z[k] = 0.0f;
    p.dir_x[k] = p.dir_y[k] = 0.0f;
    p.dir_z[k] = 1.0f;
    p.tnear[k] = 0.0f;
    p.tfar[k] = 0.0f;
    p.time[k] = 0.0f;
    p.mask[k] = 0xFFFFFFFFu;
    p.id[k] = static_cast<unsigned>(k);
    p.flags[k] = 0;
  }
  int lanes = 0;
  // Full packets go to rtcOccluded16; a partial one ray by ray (rtcOccluded1), which is as fast
  // for a few rays. (A packet with one valid lane was once thought to hang; it does not.)
  auto flush = [&] {
    if (lanes == 0) return;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    if (lanes == kPacket) {
      // Incoherent: these rays start at scattered surface points. Embree 3.13.5's coherent
      // occlusion path (RTC_INTERSECT_CONTEXT_FLAG_COHERENT) spun for ever on an ordinary packet
      // of them, after an earlier registration in the same process (the hang peg002 saw;
      // RegistrationOnTheSimulatedBench.RodInThreeCamerasFixesTheDepthAlongCcd3 hung there every
      // time); the same packet alone never hung.
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
      rtcOccluded16(valid, impl_->top, &context, &p);
    } else {
      for (int k = 0; k < lanes; ++k) {
        RTCRay r;
        r.org_x = p.org_x[k];
        r.org_y = p.org_y[k];
        r.org_z = p.org_z[k];
        r.tnear = p.tnear[k];
        r.dir_x = p.dir_x[k];
        r.dir_y = p.dir_y[k];
        r.dir_z = p.dir_z[k];
        r.time = 0.0f;
        r.tfar = p.tfar[k];
        r.mask = 0xFFFFFFFFu;
        r.id = static_cast<unsigned>(k);
        r.flags = 0;
        rtcOccluded1(impl_->top, &context, &r);
        p.tfar[k] = r.tfar;
      }
    }
    for (int k = 0; k < lanes; ++k) {
      out[lane_point[k]] = p.tfar[k] == -std::numeric_limits<float>::infinity() ? 0 : 1;
    }
    lanes = 0;
  };

  for (std::size_t i = 0; i < points_world.size(); ++i) {
    const Eigen::Vector3d& point = points_world[i];
    const Eigen::Vector3d pc = camera.cam_from_world * point;
    const double depth = pc.z();
    out[i] = 0;
    if (!(depth >= camera.near_mm && depth <= camera.far_mm)) continue;
    if (options.require_in_image) {
      const Eigen::Vector2d uv = std::visit([&](const auto& in) { return in.project(pc); }, camera.intrinsics);
      if (!uv.allFinite() || uv.x() < -0.5 || uv.y() < -0.5 || uv.x() >= camera.width - 0.5 ||
          uv.y() >= camera.height - 0.5) {
        continue;
      }
    }
    Eigen::Vector3d direction;
    double length;  // from the point back to the near plane
    if (camera.is_pinhole()) {
      const Eigen::Vector3d v = centre - point;
      const double distance = v.norm();
      direction = v / distance;
      length = distance * (1.0 - camera.near_mm / depth);
    } else {
      direction = towards_camera;
      length = depth - camera.near_mm;
    }
    if (!(length > options.epsilon_mm)) {
      out[i] = 1;  // nothing can lie between the point and the near plane
      continue;
    }
    const int k = lanes;
    valid[k] = -1;
    p.org_x[k] = static_cast<float>(point.x());
    p.org_y[k] = static_cast<float>(point.y());
    p.org_z[k] = static_cast<float>(point.z());
    p.tnear[k] = epsilon;
    p.dir_x[k] = static_cast<float>(direction.x());
    p.dir_y[k] = static_cast<float>(direction.y());
    p.dir_z[k] = static_cast<float>(direction.z());
    p.time[k] = 0.0f;
    p.tfar[k] = static_cast<float>(length);
    p.mask[k] = 0xFFFFFFFFu;
    p.id[k] = static_cast<unsigned>(k);
    p.flags[k] = 0;
    lane_point[k] = i;
    if (++lanes == kPacket) flush();
  }
  flush();
  impl_->device.check("visibility query for camera '" + camera.name + "'");
}

std::vector<std::uint8_t> RayCaster::visible(const Camera& camera, std::span<const Eigen::Vector3d> points_world,
                                             const VisibilityOptions& options) const {
  std::vector<std::uint8_t> out(points_world.size());
  visible(camera, points_world, out, options);
  return out;
}

bool RayCaster::visible(const Camera& camera, const Eigen::Vector3d& point_world,
                        const VisibilityOptions& options) const {
  std::uint8_t out = 0;
  visible(camera, std::span<const Eigen::Vector3d>(&point_world, 1), std::span<std::uint8_t>(&out, 1), options);
  return out != 0;
}

}  // namespace loupe::tracking
