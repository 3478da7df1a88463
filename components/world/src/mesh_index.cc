#include "glocal/world/mesh_index.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>

namespace glocal::world {

namespace {

std::string ErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "none";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "error " + std::to_string(static_cast<int>(code));
}

// Collects Embree's messages while the scene is built.
void RecordError(void* user, RTCError code, const char* message) {
  auto* out = static_cast<std::string*>(user);
  if (!out->empty()) *out += "; ";
  *out += ErrorName(code) + (message != nullptr ? std::string(": ") + message : std::string());
}

// After the build only misuse or exhausted memory gets here; neither is an expected failure.
void AbortOnError(void*, RTCError code, const char* message) {
  std::fprintf(stderr, "glocal: Embree error: %s%s%s\n", ErrorName(code).c_str(),
               message != nullptr ? ": " : "", message != nullptr ? message : "");
  std::abort();
}

float ToFloatRange(double max_distance_m) {
  assert(max_distance_m >= 0.0);
  return max_distance_m < std::numeric_limits<float>::max()
             ? static_cast<float>(max_distance_m)
             : std::numeric_limits<float>::infinity();
}

struct ClosestQuery {
  const float* vertices;      // x, y, z per vertex
  const uint32_t* triangles;  // three indices per triangle
  Vector3 p;
  double best_distance;
  float radius_margin;  // covers rounding p and the distance to float for Embree's culling
};

Vector3 VertexAt(const float* vertices, uint32_t i) {
  const float* v = vertices + 3 * static_cast<size_t>(i);
  return Vector3(v[0], v[1], v[2]);
}

bool ClosestPointCallback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<ClosestQuery*>(args->userPtr);
  const uint32_t* t = q->triangles + 3 * static_cast<size_t>(args->primID);
  const double d =
      (ClosestPointOnTriangle(q->p, VertexAt(q->vertices, t[0]), VertexAt(q->vertices, t[1]),
                              VertexAt(q->vertices, t[2])) -
       q->p)
          .norm();
  if (d >= q->best_distance) return false;
  q->best_distance = d;
  // Shrinking the radius prunes the rest of the traversal.
  args->query->radius = static_cast<float>(d) + q->radius_margin;
  return true;
}

}  // namespace

struct MeshIndex::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  const float* vertices = nullptr;      // Embree's vertex buffer, alive as long as the scene
  const uint32_t* triangles = nullptr;  // Embree's index buffer
  size_t num_triangles = 0;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  Vector3 Normal(uint32_t triangle) const {
    const uint32_t* t = triangles + 3 * static_cast<size_t>(triangle);
    const Vector3 a = VertexAt(vertices, t[0]);
    return (VertexAt(vertices, t[1]) - a).cross(VertexAt(vertices, t[2]) - a);
  }
};

MeshIndex::MeshIndex(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MeshIndex::~MeshIndex() = default;
MeshIndex::MeshIndex(MeshIndex&&) noexcept = default;
MeshIndex& MeshIndex::operator=(MeshIndex&&) noexcept = default;

Result<MeshIndex> MeshIndex::Create(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return Error{"mesh index: the mesh has no triangles"};
  const size_t num_vertices = mesh.vertices.size();
  for (size_t i = 0; i < num_vertices; ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return Error{"mesh index: vertex " + std::to_string(i) + " is not finite"};
    }
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int index = mesh.triangles[i][k];
      if (index < 0 || static_cast<size_t>(index) >= num_vertices) {
        return Error{"mesh index: triangle " + std::to_string(i) + " refers to vertex " +
                     std::to_string(index) + " of a mesh with " + std::to_string(num_vertices) +
                     " vertices"};
      }
    }
  }

  auto impl = std::make_unique<Impl>();
  // One build thread: Embree's parallel builders may order the BVH differently from run to run,
  // which can change which of two coincident triangles a ray reports; the result must be
  // reproducible bit for bit.
  impl->device = rtcNewDevice("threads=1");
  if (impl->device == nullptr) {
    return Error{"mesh index: Embree device creation failed: " +
                 ErrorName(rtcGetDeviceError(nullptr))};
  }
  std::string errors;
  rtcSetDeviceErrorFunction(impl->device, RecordError, &errors);
  const auto failed = [&](const std::string& what) -> Error {
    rtcSetDeviceErrorFunction(impl->device, nullptr, nullptr);
    return Error{"mesh index: " + what + " failed: " + (errors.empty() ? "Embree error" : errors)};
  };

  impl->scene = rtcNewScene(impl->device);
  if (impl->scene == nullptr) return failed("scene creation");
  rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geometry = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (geometry == nullptr) return failed("geometry creation");
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), num_vertices));
  auto* triangles = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), mesh.triangles.size()));
  if (vertices == nullptr || triangles == nullptr) {
    rtcReleaseGeometry(geometry);
    return failed("buffer allocation");
  }
  for (size_t i = 0; i < num_vertices; ++i) {
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = mesh.vertices[i][k];
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) triangles[3 * i + k] = static_cast<uint32_t>(mesh.triangles[i][k]);
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl->scene, geometry);
  rtcReleaseGeometry(geometry);  // the scene holds its own reference
  rtcCommitScene(impl->scene);
  if (rtcGetDeviceError(impl->device) != RTC_ERROR_NONE || !errors.empty()) {
    return failed("scene build");
  }
  rtcSetDeviceErrorFunction(impl->device, AbortOnError, nullptr);
  impl->vertices = vertices;
  impl->triangles = triangles;
  impl->num_triangles = mesh.triangles.size();
  return MeshIndex(std::move(impl));
}

size_t MeshIndex::num_triangles() const { return impl_->num_triangles; }

double MeshIndex::Distance(const Vector3& p, double max_distance_m) const {
  assert(max_distance_m >= 0.0);
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0.0f;
  // Embree culls with the float position and radius; the margin keeps every triangle the
  // double-precision test could accept inside the search sphere.
  const float margin = 8.0f * std::numeric_limits<float>::epsilon() *
                       ToFloatRange(1.0 + p.cwiseAbs().maxCoeff() + max_distance_m);
  query.radius = ToFloatRange(max_distance_m) + margin;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  ClosestQuery closest{impl_->vertices, impl_->triangles, p, max_distance_m, margin};
  rtcPointQuery(impl_->scene, &query, &context, ClosestPointCallback, &closest);
  return std::min(closest.best_distance, max_distance_m);
}

std::optional<RayHit> MeshIndex::Raycast(const Vector3& origin, const Vector3& direction,
                                         double max_distance_m) const {
  const double length = direction.norm();
  assert(length > 0.0);
  const Vector3 d = direction / length;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(d.x());
  rh.ray.dir_y = static_cast<float>(d.y());
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = ToFloatRange(max_distance_m);
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  RayHit hit;
  hit.distance_m = rh.ray.tfar;
  hit.triangle = static_cast<int32_t>(rh.hit.primID);
  hit.front_face = impl_->Normal(rh.hit.primID).dot(d) < 0.0;
  return hit;
}

void MeshIndex::CastMany(const Vector3& origin, std::span<const Eigen::Vector3f> unit_directions,
                         double max_distance_m, std::span<float> ranges_out) const {
  assert(unit_directions.size() == ranges_out.size());
  constexpr size_t kPacket = 16;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  // A scan's rays share their origin and sweep the directions in order.
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const float ox = static_cast<float>(origin.x());
  const float oy = static_cast<float>(origin.y());
  const float oz = static_cast<float>(origin.z());
  const float tfar = ToFloatRange(max_distance_m);
  RTCRayHit16 packet;
  alignas(64) int valid[kPacket];
  const size_t n = unit_directions.size();
  for (size_t begin = 0; begin < n; begin += kPacket) {
    const size_t count = std::min(kPacket, n - begin);
    for (size_t k = 0; k < kPacket; ++k) {
      const bool active = k < count;
      valid[k] = active ? -1 : 0;
      const Eigen::Vector3f d = active ? unit_directions[begin + k] : Eigen::Vector3f::UnitX();
      packet.ray.org_x[k] = ox;
      packet.ray.org_y[k] = oy;
      packet.ray.org_z[k] = oz;
      packet.ray.dir_x[k] = d.x();
      packet.ray.dir_y[k] = d.y();
      packet.ray.dir_z[k] = d.z();
      packet.ray.tnear[k] = 0.0f;
      packet.ray.tfar[k] = tfar;
      packet.ray.time[k] = 0.0f;
      packet.ray.mask[k] = 0xFFFFFFFFu;
      packet.ray.id[k] = static_cast<unsigned>(k);
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->scene, &context, &packet);
    for (size_t k = 0; k < count; ++k) {
      ranges_out[begin + k] = packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID
                                  ? std::numeric_limits<float>::infinity()
                                  : packet.ray.tfar[k];
    }
  }
}

double MeshIndex::PolylineClearance(const std::vector<Vector3>& polyline, double step_m) const {
  assert(step_m > 0.0);
  double best = std::numeric_limits<double>::infinity();
  if (polyline.empty()) return best;
  best = Distance(polyline.front(), best);
  for (size_t i = 1; i < polyline.size(); ++i) {
    const Vector3& a = polyline[i - 1];
    const Vector3& b = polyline[i];
    const double length = (b - a).norm();
    const int samples = std::max(1, static_cast<int>(std::ceil(length / step_m)));
    for (int s = 1; s <= samples; ++s) {
      // Querying within the current minimum only looks for points that lower it.
      best = Distance(a + (b - a) * (static_cast<double>(s) / samples), best);
    }
  }
  return best;
}

}  // namespace glocal::world
