// final_gather: one more bounce of light, computed at the display point itself, from a
// coarse radiosity solution (lecture section 7; M. F. Cohen and J. R. Wallace, Radiosity and
// Realistic Image Synthesis, 1993, chapter 9 on rendering). At a point x on element i,
//
//     B(x) = E(x) + rho(x) [ D(x) + I(x) ]
//
//   D(x), the direct light, by sampling the emitters with shadow rays (point to area):
//     D(x) = int_emitters E(y) V(x, y) cos(theta_x) cos(theta_y) / (pi r^2) dA_y
//          ~ 1/L sum_k E(y_k) V(x, y_k) cos cos / (pi r_k^2) / p(y_k),
//     y_k chosen by picking an emitting element j with probability P_j / P (its power
//     A_j sum_c E_jc against the total) and a point uniform on it: p(y) = P_j / (P A_j).
//   I(x), the indirect light, by gathering the coarse solution with cosine-weighted
//     hemisphere rays (pdf cos(theta) / pi, so the cosine and the 1/pi cancel):
//     I(x) = int_hemisphere (B(y) - E(y)) cos(theta) / pi dw ~ 1/M sum_k (B_j(k) - E_j(k)),
//     j(k) the element that ray k hits on its front side (a back face or the sky gives 0).
//     The emission is subtracted because D(x) counts it already.
//
// Why it works from a coarse solution: the error of the coarse B is averaged over the whole
// hemisphere by the gather, and the sharp parts of the light (shadows, the bright spot under
// the lamp) come from D(x), point by point, where no mesh could resolve them. Its own error is
// Monte Carlo noise, falling as 1/sqrt(samples); on the furnace (B = E / (1 - rho)
// everywhere) it is exact in expectation.
//
// Parameters:
//   samples        M, hemisphere rays per point (indirect)
//   light_samples  L, shadow rays per point (direct)
//   direct         add D(x) (false: only the gathered indirect light and the emission)
//   indirect       add I(x) (false: only the direct light and the emission)
//   stratified     jittered strata (true): of a point's `count` samples, the first n^2
//                  (n = floor(sqrt(count))) take one cell each of an n x n grid over the
//                  unit square of their two uniforms, the rest are independent. Each sample
//                  is still uniform, so the estimate stays unbiased; its variance falls
//                  faster than 1/count where the integrand is smooth (the light's cosines,
//                  a wall's radiosity seen across the hemisphere). For the direct light the
//                  first uniform also picks the emitting element (through P_j / P) and is
//                  rescaled to a uniform within it, so the strata cover the lights' area.
//                  false: independent samples (the kernel's numbers before the strata).
// Random numbers keyed by (the run's seed, the caller's sample key): the same point key gives
// the same value on any thread. Rays through Embree (formfactors/embree_scene.h), 16 at a time.
// statistics(): rays traced (shadow and hemisphere).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>

#include "core/display.h"
#include "core/random.h"
#include "core/services.h"
#include "formfactors/embree_scene.h"

namespace rad {

class FinalGatherDisplay final : public Display {
public:
    explicit FinalGatherDisplay(const Params& params)
        : samples_(std::size_t(params.integer("samples"))),
          light_samples_(std::size_t(params.integer("light_samples"))),
          direct_(params.boolean("direct")),
          indirect_(params.boolean("indirect")),
          stratified_(params.boolean("stratified")) {}

    void prepare(const Mesh& mesh, const std::vector<Rgb>& radiosity, const RunContext& context) override {
        mesh_ = &mesh;
        radiosity_ = &radiosity;
        seed_ = context.seed;
        // The run's shared Embree scene (core/services.h) when the caller has one for this mesh.
        owned_scene_.reset();
        if (context.services && &context.services->mesh() == &mesh) {
            scene_ = &context.services->rays();
        } else {
            owned_scene_ = std::make_unique<EmbreeScene>(mesh);
            scene_ = owned_scene_.get();
        }
        frames_.clear();
        samplers_.clear();
        emitters_.clear();
        emitter_cdf_.clear();
        frames_.reserve(mesh.size());
        double power = 0.0;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const Element& e = mesh.elements[i];
            frames_.emplace_back(e.normal);
            const double p = e.area * (e.emission.r + e.emission.g + e.emission.b);  // P_j = A_j sum_c E_jc
            samplers_.emplace_back(p > 0.0 ? ElementSampler(mesh.polygon(i)) : ElementSampler());
            if (!(p > 0.0)) continue;
            power += p;
            emitters_.push_back(i);
            emitter_cdf_.push_back(power);
        }
        for (double& c : emitter_cdf_) c /= power;
        if (!emitter_cdf_.empty()) emitter_cdf_.back() = 1.0;
        total_power_ = power;
    }

    Rgb radiosityAt(long element, const Vec3& point, std::uint64_t sample_key) const override {
        const FlushDenormalsGuard guard;
        const Element& e = mesh_->elements[std::size_t(element)];
        const Vec3 x = point - e.normal * glm::dot(e.normal, point - e.centroid);  // onto the element's plane
        Rng rng(seed_, sample_key, 0x46475448u);  // "FGTH": this kernel's stream
        Rgb gathered(0.0);
        std::uint64_t rays = 0;
        if (direct_ && !emitters_.empty()) gathered += directLight(e, x, rng, rays);
        if (indirect_) gathered += indirectLight(e, x, std::size_t(element), rng, rays);
        rays_.fetch_add(rays, std::memory_order_relaxed);
        return e.emission + e.reflectance * gathered;  // B(x) = E(x) + rho(x) [D(x) + I(x)]
    }

    nlohmann::json statistics() const override { return {{"rays", rays_.load()}}; }

private:
    static constexpr std::size_t kPacket = 16;

    // The k-th of `count` pairs of uniforms: jittered in cell k of an n x n grid (n^2 <= count),
    // independent past the grid or when not stratified.
    std::pair<double, double> strataPair(std::size_t k, std::size_t count, Rng& rng) const {
        const double a = rng.uniform(), b = rng.uniform();
        if (!stratified_) return {a, b};
        const std::size_t n = std::size_t(std::sqrt(double(count)));
        if (k >= n * n) return {a, b};
        const double cell = 1.0 / double(n);
        return {std::min((double(k / n) + a) * cell, 1.0 - 0x1.0p-53), std::min((double(k % n) + b) * cell, 1.0 - 0x1.0p-53)};
    }

    static void startRay(RTCRay16& r, std::size_t k, const std::array<float, 3>& o, const Vec3& d, float tfar) {
        r.org_x[k] = o[0], r.org_y[k] = o[1], r.org_z[k] = o[2];
        r.dir_x[k] = float(d.x), r.dir_y[k] = float(d.y), r.dir_z[k] = float(d.z);
        r.tnear[k] = 0.0f, r.tfar[k] = tfar, r.time[k] = 0.0f;
        r.mask[k] = 0xFFFFFFFFu, r.id[k] = 0, r.flags[k] = 0;
    }

    // D(x) ~ 1/L sum_k E(y_k) V(x, y_k) cos cos / (pi r^2) / p(y_k), shadow rays 16 at a time.
    Rgb directLight(const Element& e, const Vec3& x, Rng& rng, std::uint64_t& rays) const {
        const auto origin = scene_->toLocal(x + e.normal * scene_->offset());
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        alignas(64) RTCRay16 packet;
        alignas(64) int valid[kPacket];
        Rgb weight[kPacket];
        Rgb sum(0.0);
        for (std::size_t done = 0; done < light_samples_; done += kPacket) {
            const std::size_t count = std::min(kPacket, light_samples_ - done);
            bool any = false;
            for (std::size_t k = 0; k < kPacket; ++k) {
                valid[k] = 0;
                if (k >= count) continue;
                std::size_t pick;
                double u2, u3;
                if (stratified_) {
                    // u picks element j with probability P_j / P, then is rescaled to a uniform in it.
                    const auto [u, v] = strataPair(done + k, light_samples_, rng);
                    pick = std::min(std::size_t(std::upper_bound(emitter_cdf_.begin(), emitter_cdf_.end(), u) -
                                                emitter_cdf_.begin()),
                                    emitters_.size() - 1);
                    const double low = pick > 0 ? emitter_cdf_[pick - 1] : 0.0;
                    u2 = std::clamp((u - low) / (emitter_cdf_[pick] - low), 0.0, 1.0 - 0x1.0p-53);
                    u3 = v;
                } else {
                    const double u = rng.uniform();
                    u2 = rng.uniform(), u3 = rng.uniform();
                    pick = std::size_t(std::lower_bound(emitter_cdf_.begin(), emitter_cdf_.end(), u) - emitter_cdf_.begin());
                }
                const std::size_t j = emitters_[std::min(pick, emitters_.size() - 1)];  // P_j / P
                const Element& light = mesh_->elements[j];
                const Vec3 y = samplers_[j].sample(u2, u3);  // uniform on A_j
                const Vec3 d = y - x;
                const double r2 = glm::dot(d, d);
                const double cos_x = glm::dot(e.normal, d), cos_y = -glm::dot(light.normal, d);  // times r each
                if (!(cos_x > 0.0 && cos_y > 0.0 && r2 > 0.0)) continue;  // one-sided: faces away
                // E(y) cos cos / (pi r^2) / p(y), p(y) = P_j / (P A_j)
                const double power_j = light.area * (light.emission.r + light.emission.g + light.emission.b);
                weight[k] = light.emission * (cos_x * cos_y / (std::numbers::pi * r2 * r2)) *
                            (light.area * total_power_ / power_j);
                const auto target = scene_->toLocal(y + light.normal * scene_->offset());
                const Vec3 to(double(target[0]) - origin[0], double(target[1]) - origin[1], double(target[2]) - origin[2]);
                startRay(packet, k, origin, to, 1.0f);  // unnormalised: the lifted y at t = 1
                valid[k] = -1;
                any = true;
            }
            if (!any) continue;
            rtcOccluded16(valid, scene_->handle(), &context, &packet);
            for (std::size_t k = 0; k < count; ++k) {
                if (!valid[k]) continue;
                ++rays;
                if (packet.tfar[k] >= 0.0f) sum += weight[k];  // V = 1: Embree sets tfar = -inf when blocked
            }
        }
        return sum / double(light_samples_);
    }

    // I(x) ~ 1/M sum_k (B_j(k) - E_j(k)), cosine-weighted hemisphere rays 16 at a time.
    Rgb indirectLight(const Element& e, const Vec3& x, std::size_t element, Rng& rng, std::uint64_t& rays) const {
        const auto origin = scene_->toLocal(x + e.normal * scene_->offset());
        const Frame& frame = frames_[element];
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        alignas(64) RTCRayHit16 packet;
        alignas(64) int valid[kPacket];
        Rgb sum(0.0);
        const auto uniform32 = [&rng] { return double(rng.nextUint()) * 0x1.0p-32; };
        for (std::size_t done = 0; done < samples_; done += kPacket) {
            const std::size_t count = std::min(kPacket, samples_ - done);
            for (std::size_t k = 0; k < kPacket; ++k) {
                valid[k] = k < count ? -1 : 0;
                if (k >= count) continue;
                Vec3 direction;  // pdf cos(theta) / pi
                if (stratified_) {
                    const auto [u1, u2] = strataPair(done + k, samples_, rng);
                    direction = cosineDirection(frame, u1, u2);  // Malley: the strata of the disc, lifted
                } else {
                    direction = cosineDirectionByRejection(frame, uniform32);
                }
                startRay(packet.ray, k, origin, direction, std::numeric_limits<float>::infinity());
                packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, scene_->handle(), &context, &packet);
            for (std::size_t k = 0; k < count; ++k) {
                if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;  // the sky: nothing
                const std::size_t j = std::size_t(scene_->elementOf(packet.hit.primID[k]));
                const Vec3& nj = mesh_->elements[j].normal;
                const RTCRay16& r = packet.ray;
                if (nj.x * r.dir_x[k] + nj.y * r.dir_y[k] + nj.z * r.dir_z[k] >= 0.0) continue;  // a back face
                sum += (*radiosity_)[j] - mesh_->elements[j].emission;  // B_j - E_j: the direct part is D(x)'s
            }
            rays += count;
        }
        return sum / double(samples_);
    }

    std::size_t samples_, light_samples_;
    bool direct_, indirect_, stratified_;
    const Mesh* mesh_ = nullptr;
    const std::vector<Rgb>* radiosity_ = nullptr;
    std::uint64_t seed_ = 1;
    const EmbreeScene* scene_ = nullptr;
    std::unique_ptr<EmbreeScene> owned_scene_;
    std::vector<Frame> frames_;
    std::vector<ElementSampler> samplers_;   // emitters only (others left empty)
    std::vector<std::size_t> emitters_;      // elements with P_j > 0
    std::vector<double> emitter_cdf_;        // cumulative P_j / P, last = 1
    double total_power_ = 0.0;
    mutable std::atomic<std::uint64_t> rays_{0};
};

}  // namespace rad

RAD_REGISTER_DISPLAY(rad::FinalGatherDisplay, "final_gather",
                     "direct light by shadow rays + the coarse solution gathered by hemisphere rays, per point",
                     {rad::ParamSpec::integer("samples", 64, 1, 1 << 20, "hemisphere rays per point (indirect light)"),
                      rad::ParamSpec::integer("light_samples", 16, 1, 1 << 20, "shadow rays per point (direct light)"),
                      rad::ParamSpec::boolean("direct", true, "add the direct light, sampled from the emitters"),
                      rad::ParamSpec::boolean("indirect", true, "add the indirect light, gathered from the solution"),
                      rad::ParamSpec::boolean("stratified", true,
                                              "jittered strata over each point's samples (false: independent samples)")})
