// An Embree 3 scene of a mesh's elements, and the sampling helpers that Monte Carlo
// form-factor and stochastic-radiosity kernels share.
//
// EmbreeScene: one Embree device and one static scene per instance (no global state: two
// kernels may hold two scenes side by side). All elements go into ONE quad geometry: an
// element with n vertices (convex, counter-clockwise) becomes a fan of quads
// (v0, v1, v2, v3), (v0, v3, v4, v5), ..., a last triangle stored as the quad (a, b, c, c),
// so that primID -> element id is one table lookup. Embree works in single precision, so
// vertices are stored relative to the centre of the scene's bounding box: toLocal() maps a
// world point into that frame. Ray origins leave a surface at offset() = 2e-6 x the scene's
// diameter along the surface normal (about 30 float ulps of the recentred coordinates),
// which keeps them off the surface they start on without a measurable bias (about 2e-6 relative in the form factors near shared edges),
// and still starts them below a plate 1e-5 of the scene away (scenes/hard/near_plates_1e-5).
//
// Which side was hit is decided with the element's double-precision normal (the hit's
// front side is the one the ray comes from when dot(direction, normal) < 0), not with
// Embree's own Ng convention.
//
// Call traceGuard() (or set FTZ/DAZ yourself) on every thread that traces: Embree expects
// denormals flushed to zero for speed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <embree3/rtcore.h>

#include "core/types.h"

namespace rad {

// Sets the MXCSR flush-to-zero and denormals-are-zero bits for its lifetime, then
// restores what the thread had before.
class FlushDenormalsGuard {
public:
    FlushDenormalsGuard();
    ~FlushDenormalsGuard();
    FlushDenormalsGuard(const FlushDenormalsGuard&) = delete;
    FlushDenormalsGuard& operator=(const FlushDenormalsGuard&) = delete;

private:
    unsigned flush_zero_, denormals_zero_;
};

class EmbreeScene {
public:
    explicit EmbreeScene(const Mesh& mesh);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    RTCScene handle() const { return scene_; }
    const Vec3& centre() const { return centre_; }
    double diameter() const { return diameter_; }
    double offset() const { return offset_; }  // ray origin offset along the normal
    // The element a hit primitive belongs to.
    int elementOf(unsigned prim_id) const { return prim_to_element_[prim_id]; }
    std::size_t primitiveCount() const { return prim_to_element_.size(); }

    // World point -> the scene's (recentred) frame, single precision.
    std::array<float, 3> toLocal(const Vec3& p) const {
        return {float(p.x - centre_.x), float(p.y - centre_.y), float(p.z - centre_.z)};
    }

private:
    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    Vec3 centre_{0.0};
    double diameter_ = 0.0, offset_ = 0.0;
    std::vector<int> prim_to_element_;
};

// Uniform-by-area points on one planar convex element, from two uniforms in [0, 1).
// A parallelogram (most elements of a uniform mesh) maps them linearly: v0 + u1 e1 + u2 e3.
// Any other convex polygon: the first uniform picks a triangle of the element's fan (by
// area) and is then rescaled for reuse, the square-root warp puts the point uniformly in
// that triangle. Inline: it is on the hot path of every ray.
class ElementSampler {
public:
    ElementSampler() = default;
    explicit ElementSampler(const std::vector<Vec3>& polygon);

    Vec3 sample(double u1, double u2) const {
        if (parallelogram_) return apex_ + e1_ * u1 + e3_ * u2;
        std::size_t k = 0;
        const std::size_t last = cdf_.size() - 1;
        while (k < last && u1 >= cdf_[k]) ++k;
        u1 = std::min(1.0, std::max(0.0, (u1 - (k > 0 ? cdf_[k - 1] : 0.0)) * inverse_width_[k]));
        const double s = std::sqrt(u1);  // uniform in the triangle (apex, apex + a, apex + b)
        return apex_ + edge_a_[k] * (s * (1.0 - u2)) + edge_b_[k] * (s * u2);
    }

    // Points for `count` pairs of uniforms (u1[k], u2[k]), into px, py, pz:
    // the points sample() gives, lane by lane (vectorised for parallelograms).
    void sample(const double* __restrict u1, const double* __restrict u2, std::size_t count, double* __restrict px,
                double* __restrict py, double* __restrict pz) const {
        if (parallelogram_) {
#pragma omp simd
            for (std::size_t k = 0; k < count; ++k) {  // v0 + u1 e1 + u2 e3
                px[k] = apex_.x + e1_.x * u1[k] + e3_.x * u2[k];
                py[k] = apex_.y + e1_.y * u1[k] + e3_.y * u2[k];
                pz[k] = apex_.z + e1_.z * u1[k] + e3_.z * u2[k];
            }
            return;
        }
        if (cdf_.size() <= 2) {  // a triangle or a general quad: one or two fan triangles, branchless
            const std::size_t last = cdf_.size() - 1;  // 0 for a triangle
            const double split = last == 1 ? cdf_[0] : 2.0;  // u1 >= split: the second triangle
            const Vec3 a0 = edge_a_[0], b0 = edge_b_[0], a1 = edge_a_[last], b1 = edge_b_[last], o = apex_;
            const double w0 = inverse_width_[0], w1 = inverse_width_[last], c0 = last == 1 ? cdf_[0] : 0.0;
#pragma omp simd
            for (std::size_t k = 0; k < count; ++k) {
                const bool upper = u1[k] >= split;
                const double v = std::min(1.0, std::max(0.0, (u1[k] - (upper ? c0 : 0.0)) * (upper ? w1 : w0)));
                const double root = std::sqrt(v), along_a = root * (1.0 - u2[k]), along_b = root * u2[k];
                px[k] = o.x + (upper ? a1.x : a0.x) * along_a + (upper ? b1.x : b0.x) * along_b;
                py[k] = o.y + (upper ? a1.y : a0.y) * along_a + (upper ? b1.y : b0.y) * along_b;
                pz[k] = o.z + (upper ? a1.z : a0.z) * along_a + (upper ? b1.z : b0.z) * along_b;
            }
            return;
        }
        for (std::size_t k = 0; k < count; ++k) {
            const Vec3 p = sample(u1[k], u2[k]);
            px[k] = p.x, py[k] = p.y, pz[k] = p.z;
        }
    }

private:
    bool parallelogram_ = false;
    Vec3 apex_{0.0}, e1_{0.0}, e3_{0.0};  // parallelogram: v0 and its two edges from v0
    std::vector<Vec3> edge_a_, edge_b_;   // per fan triangle: v_k - v0, v_k+1 - v0
    std::vector<double> cdf_;             // cumulative area fraction, last = 1
    std::vector<double> inverse_width_;   // 1 / (cdf_k - cdf_k-1)
};

// An orthonormal frame (t, b, n) around a unit normal n (Duff et al. 2017, branchless).
struct Frame {
    Vec3 t, b, n;
    explicit Frame(const Vec3& normal);
    Vec3 toWorld(double x, double y, double z) const { return t * x + b * y + n * z; }
};

// Cosine-weighted direction on the hemisphere around frame.n (Malley's method: a uniform
// point on the unit disc, lifted), pdf cos(theta) / pi.
Vec3 cosineDirection(const Frame& frame, double u1, double u2);

// The same distribution without trigonometry (what the kernels use: sincos was an eighth of
// a hemisphere ray's cost): a uniform point in the unit disc by rejection from the square
// [-1, 1]^2 (4/pi = 1.27 tries, two uniforms each, drawn from `next()`), lifted.
template <class Uniform>
Vec3 cosineDirectionByRejection(const Frame& frame, Uniform&& next) {
    double x, y, r2;
    do {
        x = 2.0 * next() - 1.0;
        y = 2.0 * next() - 1.0;
        r2 = x * x + y * y;
    } while (r2 >= 1.0);
    return frame.toWorld(x, y, std::sqrt(1.0 - r2));
}

// The point-pair integrand of the form factor, per unit area of the target:
// cos(theta_x) cos(theta_y) / (pi r^2), 0 where either cosine is not positive.
inline double pointPairKernel(const Vec3& x, const Vec3& nx, const Vec3& y, const Vec3& ny) {
    const Vec3 d = y - x;
    const double r2 = d.x * d.x + d.y * d.y + d.z * d.z;
    const double cx = nx.x * d.x + nx.y * d.y + nx.z * d.z;
    const double cy = -(ny.x * d.x + ny.y * d.y + ny.z * d.z);
    if (!(cx > 0.0 && cy > 0.0 && r2 > 0.0)) return 0.0;
    return cx * cy / (3.14159265358979323846 * r2 * r2);  // d unnormalised: cos cos / (pi r^2)
}

}  // namespace rad
