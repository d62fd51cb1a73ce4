// The Embree scene of a mesh and the shared sampling helpers (see embree_scene.h).
#include "formfactors/embree_scene.h"

#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/errors.h"
#include "core/geometry.h"

namespace rad {

FlushDenormalsGuard::FlushDenormalsGuard()
    : flush_zero_(_MM_GET_FLUSH_ZERO_MODE()), denormals_zero_(_MM_GET_DENORMALS_ZERO_MODE()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

FlushDenormalsGuard::~FlushDenormalsGuard() {
    _MM_SET_FLUSH_ZERO_MODE(flush_zero_);
    _MM_SET_DENORMALS_ZERO_MODE(denormals_zero_);
}

namespace {

std::string embreeErrorText(RTCError code) {
    switch (code) {
        case RTC_ERROR_NONE: return "no error";
        case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
        case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
        case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
        case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
        case RTC_ERROR_CANCELLED: return "cancelled";
        default: return "unknown error";
    }
}

void check(RTCDevice device, const char* what) {
    const RTCError code = rtcGetDeviceError(device);
    if (code != RTC_ERROR_NONE)
        throw NumericalError(std::string("Embree: ") + what + " failed: " + embreeErrorText(code));
}

}  // namespace

EmbreeScene::EmbreeScene(const Mesh& mesh) {
    // Bounding box of the points the elements use.
    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const Element& e : mesh.elements)
        for (int v : e.vertex_ids) {
            lo = glm::min(lo, mesh.points[std::size_t(v)]);
            hi = glm::max(hi, mesh.points[std::size_t(v)]);
        }
    if (mesh.elements.empty()) lo = hi = Vec3(0.0);
    centre_ = 0.5 * (lo + hi);
    diameter_ = std::max(glm::length(hi - lo), 1e-30);
    // About 30 float ulps of the largest recentred coordinate: far above the rounding of the
    // stored vertices, and below a gap of 1e-5 of the scene between two plates.
    offset_ = 2e-6 * diameter_;

    device_ = rtcNewDevice(nullptr);
    if (!device_) throw NumericalError("Embree: cannot create a device: " + embreeErrorText(rtcGetDeviceError(nullptr)));

    // Vertices (recentred, float) and quads (fans; a triangle repeats its last index).
    std::vector<float> vertices;
    vertices.reserve(mesh.points.size() * 3);
    for (const Vec3& p : mesh.points) {
        const auto local = toLocal(p);
        vertices.insert(vertices.end(), local.begin(), local.end());
    }
    std::vector<unsigned> quads;
    for (std::size_t id = 0; id < mesh.size(); ++id) {
        const auto& ids = mesh.elements[id].vertex_ids;
        for (std::size_t k = 1; k + 1 < ids.size(); k += 2) {
            const unsigned a = unsigned(ids[0]), b = unsigned(ids[k]), c = unsigned(ids[k + 1]);
            const unsigned d = k + 2 < ids.size() ? unsigned(ids[k + 2]) : c;
            quads.insert(quads.end(), {a, b, c, d});
            prim_to_element_.push_back(int(id));
        }
    }

    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    if (!quads.empty()) {
        RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_QUAD);
        // (Embree allocates these buffers itself, with the padding its SIMD loads need.)
        float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                3 * sizeof(float), mesh.points.size()));
        check(device_, "vertex buffer");
        std::copy(vertices.begin(), vertices.end(), vb);
        unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4,
                                                                      4 * sizeof(unsigned), quads.size() / 4));
        check(device_, "index buffer");
        std::copy(quads.begin(), quads.end(), ib);
        rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
        rtcCommitGeometry(geometry);
        rtcAttachGeometryByID(scene_, geometry, 0);
        rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(scene_);
    check(device_, "scene build");
}

EmbreeScene::~EmbreeScene() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
}

ElementSampler::ElementSampler(const std::vector<Vec3>& polygon) {
    apex_ = polygon.front();
    if (polygon.size() == 4) {
        const Vec3 e1 = polygon[1] - polygon[0], e3 = polygon[3] - polygon[0];
        const double size = std::max(glm::length(e1), glm::length(e3));
        if (glm::length(polygon[2] - polygon[0] - e1 - e3) <= 1e-12 * size) {
            parallelogram_ = true;
            e1_ = e1;
            e3_ = e3;
            return;
        }
    }
    double total = 0.0;
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        edge_a_.push_back(polygon[k] - apex_);
        edge_b_.push_back(polygon[k + 1] - apex_);
        total += 0.5 * glm::length(glm::cross(edge_a_.back(), edge_b_.back()));
        cdf_.push_back(total);
    }
    for (double& c : cdf_) c = total > 0.0 ? c / total : 1.0;
    cdf_.back() = 1.0;
    for (std::size_t k = 0; k < cdf_.size(); ++k) {
        const double width = cdf_[k] - (k > 0 ? cdf_[k - 1] : 0.0);
        inverse_width_.push_back(width > 0.0 ? 1.0 / width : 0.0);
    }
}

Frame::Frame(const Vec3& normal) : n(normal) {
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z);
    const double c = n.x * n.y * a;
    t = Vec3(1.0 + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = Vec3(c, sign + n.y * n.y * a, -n.y);
}

Vec3 cosineDirection(const Frame& frame, double u1, double u2) {
    const double r = std::sqrt(u1);
    const double phi = 2.0 * std::numbers::pi * u2;
    const double x = r * std::cos(phi), y = r * std::sin(phi);
    const double z = std::sqrt(std::max(0.0, 1.0 - u1));
    return frame.toWorld(x, y, z);
}


}  // namespace rad
