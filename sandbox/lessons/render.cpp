#include "lessons/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "formfactors/embree_scene.h"

namespace rad::lessons {

SceneRenderer::SceneRenderer(const Mesh& mesh) : mesh_(mesh), embree_(std::make_unique<EmbreeScene>(mesh)) {}
SceneRenderer::~SceneRenderer() = default;

fig::Image SceneRenderer::render(const RenderSettings& settings, const Shader& shade) const {
    fig::Image image;
    image.width = settings.width;
    image.height = settings.height;
    image.rgb.assign(std::size_t(image.width) * std::size_t(image.height) * 3, 0);
    // The pinhole camera's frame: forward f, right r, up u; the image plane at distance 1
    // spans tan(fov / 2) vertically and aspect times that horizontally.
    const Camera& c = settings.camera;
    const Vec3 forward = glm::normalize(c.look_at - c.position);
    const Vec3 right = glm::normalize(glm::cross(forward, c.up));
    const Vec3 up = glm::cross(right, forward);
    const double half_height = std::tan(0.5 * c.vertical_fov_degrees * 3.14159265358979323846 / 180.0);
    const double half_width = half_height * double(image.width) / double(image.height);
    const int s = std::max(1, settings.rays_per_axis);
    const Rgb background(0.16, 0.17, 0.20), back_face(0.30, 0.08, 0.30);
    const auto origin = embree_->toLocal(c.position);

    tbb::parallel_for(tbb::blocked_range<int>(0, image.height), [&](const tbb::blocked_range<int>& rows) {
        FlushDenormalsGuard guard;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        for (int y = rows.begin(); y < rows.end(); ++y) {
            for (int x = 0; x < image.width; ++x) {
                Rgb sum(0.0);
                for (int sy = 0; sy < s; ++sy) {
                    for (int sx = 0; sx < s; ++sx) {
                        // The sub-pixel's centre in [-1, 1]^2 of the image plane (y up).
                        const double px = 2.0 * (x + (sx + 0.5) / s) / image.width - 1.0;
                        const double py = 1.0 - 2.0 * (y + (sy + 0.5) / s) / image.height;
                        const Vec3 d = glm::normalize(forward + right * (px * half_width) + up * (py * half_height));
                        RTCRayHit hit{};
                        hit.ray.org_x = origin[0], hit.ray.org_y = origin[1], hit.ray.org_z = origin[2];
                        hit.ray.dir_x = float(d.x), hit.ray.dir_y = float(d.y), hit.ray.dir_z = float(d.z);
                        hit.ray.tnear = 0.0f;
                        hit.ray.tfar = std::numeric_limits<float>::infinity();
                        hit.ray.mask = 0xFFFFFFFFu;
                        hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                        hit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                        rtcIntersect1(embree_->handle(), &context, &hit);
                        if (hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
                            sum += background;
                            continue;
                        }
                        const long element = embree_->elementOf(hit.hit.primID);
                        // Polygons are one-sided: the front is seen when the ray runs against the normal.
                        if (glm::dot(d, mesh_.elements[std::size_t(element)].normal) >= 0.0) {
                            sum += back_face;
                            continue;
                        }
                        const std::uint64_t key =
                            ((std::uint64_t(y) * std::uint64_t(image.width) + std::uint64_t(x)) * std::uint64_t(s) +
                             std::uint64_t(sy)) * std::uint64_t(s) + std::uint64_t(sx);
                        sum += shade(element, c.position + d * double(hit.ray.tfar), key);
                    }
                }
                const Rgb pixel = sum / double(s * s);
                for (int k = 0; k < 3; ++k)
                    image.rgb[(std::size_t(y) * std::size_t(image.width) + std::size_t(x)) * 3 + std::size_t(k)] =
                        static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(pixel[k], 0.0, 1.0)));
            }
        }
    });
    return image;
}

std::optional<fig::Point> projectToImage(const RenderSettings& settings, const Vec3& point) {
    // The inverse of render()'s ray: the point's direction in the camera's frame, divided by its
    // depth along forward, is a point of the image plane at distance 1.
    const Camera& c = settings.camera;
    const Vec3 forward = glm::normalize(c.look_at - c.position);
    const Vec3 right = glm::normalize(glm::cross(forward, c.up));
    const Vec3 up = glm::cross(right, forward);
    const Vec3 d = point - c.position;
    const double depth = glm::dot(d, forward);
    if (!(depth > 1e-9)) return std::nullopt;
    const double half_height = std::tan(0.5 * c.vertical_fov_degrees * 3.14159265358979323846 / 180.0);
    const double half_width = half_height * double(settings.width) / double(settings.height);
    const double px = glm::dot(d, right) / depth / half_width, py = glm::dot(d, up) / depth / half_height;  // in [-1, 1]
    return fig::Point{0.5 * (px + 1.0) * settings.width, 0.5 * (1.0 - py) * settings.height};
}

Camera defaultCamera(const Mesh& mesh) {
    Vec3 low(std::numeric_limits<double>::max()), high(-std::numeric_limits<double>::max());
    for (const Vec3& p : mesh.points) low = glm::min(low, p), high = glm::max(high, p);
    const Vec3 centre = 0.5 * (low + high);
    const double size = glm::length(high - low);
    Camera camera;
    camera.look_at = centre;
    camera.position = centre + Vec3(0.35, 0.45, -1.0) * (1.6 * size);
    camera.up = Vec3(0, 1, 0);
    camera.vertical_fov_degrees = 35.0;
    return camera;
}

Rgb toneMap(const Rgb& radiosity, double exposure) {
    Rgb out;
    for (int c = 0; c < 3; ++c) {
        const double v = std::max(0.0, radiosity[c] * exposure);
        out[c] = std::pow(v / (1.0 + v), 1.0 / 2.2);  // Reinhard, then the display's gamma
    }
    return out;
}

double automaticExposure(const Mesh& mesh) {
    double area = 0.0, power = 0.0, reflected = 0.0;
    for (const Element& e : mesh.elements) {
        area += e.area;
        power += e.area * (e.emission.r + e.emission.g + e.emission.b) / 3.0;          // P = sum A_i B_e,i
        reflected += e.area * (e.reflectance.r + e.reflectance.g + e.reflectance.b) / 3.0;
    }
    if (!(area > 0.0) || !(power > 0.0)) return 1.0;
    const double rho = std::min(reflected / area, 0.99);
    const double mean_radiosity = power / (area * (1.0 - rho));  // B = P / (A (1 - rho)) of a closed room
    return 1.0 / mean_radiosity;  // v = 1 there: Reinhard 0.5, mid-grey
}

Rgb falseColour(double t) {
    static const Rgb ramp[] = {{0.05, 0.05, 0.30}, {0.10, 0.35, 0.85}, {0.10, 0.80, 0.85}, {0.95, 0.90, 0.20}, {0.85, 0.10, 0.10}};
    t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4.0;
    const int k = std::min(3, int(t));
    const double f = t - k;
    return ramp[k] * (1.0 - f) + ramp[k + 1] * f;
}

}  // namespace rad::lessons
