// montecarlo: form factors WITH occlusion, by Monte Carlo integration and ray casting
// (Embree 3). Two estimators of
//
//   F_ij = 1/A_i int_Ai int_Aj V(x, y) cos(theta_x) cos(theta_y) / (pi r^2) dA_y dA_x,
//
// both unbiased (pairs: up to a clamp at 0, below):
//
// strategy=pairs (the lecture's algorithm as written). For each ordered pair (i, j), N point
//   pairs x_k on A_i and y_k on A_j, uniform by area, and a shadow ray for V(x_k, y_k):
//
//     F_ij ~ 1/(N A_i) sum_k A_i A_j V(x_k, y_k) cos(theta_xk) cos(theta_yk) / (pi r_k^2)
//
//   Error: standard deviation sigma_w / sqrt(N) with sigma_w^2 the variance of one weight
//   w = A_j V cos cos / (pi r^2). For elements far apart (relative to their size) sigma_w is
//   small. For elements that touch (share an edge or a corner, or one's edge runs across the
//   other, as a block's bottom edge across a floor element) the weight grows like 1/r^2 at
//   the contact, and sigma_w is INFINITE: the estimate converges (the mean is finite) but its
//   error does not fall like 1/sqrt(N), the sample variance never settles and rare huge
//   weights dominate (tests/test_montecarlo.cpp shows it): in a closed unit box meshed at
//   0.25, 256 pairs gave a row summing to 5.1 and single F_ij above 1. So touching pairs are
//   not estimated this way:
//   - whose input polygons no third polygon can come between: their exact form factor
//     (core/form_factor_math.h), no rays;
//   - that might be blocked: the exact UNOCCLUDED form factor as a control variate, minus
//     the part the rays find blocked, from the same point pairs and shadow rays:
//
//       F_ij ~ max(0, F_ij^exact - 1/N sum_k A_j (1 - V(x_k, y_k)) cos cos / (pi r_k^2)).
//
//     Unbiased without the max (E[A_j (1 - V) w / A_j] = F_ij^exact - F_ij); its variance is
//     that of A_j (1 - V) cos cos / (pi r^2), FINITE wherever the blocked point pairs keep a
//     distance from the contact (a blocker standing between two walls, a block on a floor:
//     next to the contact line nothing is in the way, V = 1 and the term is 0). It stays
//     infinite only where something blocks arbitrarily close to the contact (a polygon
//     through the shared edge, a surface hidden inside a solid it touches). Bias: the max
//     only acts on an estimate that fell below 0, which a nearly fully blocked pair can
//     give; it moves the estimate towards the true value (which lies in [0, F^exact]) and
//     its mean up by at most E[max(0, -estimate)]. F^exact is good to about 1e-10.
//     Measured on a floor and a wall behind a plate (tests/test_montecarlo.cpp, 200 seeds):
//     the spread falls by 2.15 and 2.01 (both directions) from N = 1024 to 4096, as 1/sqrt(N)
//     gives 2, and is 0.0007 at 4096; the plain estimator's fell by 3.10 and 1.11, to 0.020
//     and 0.025.
//   Cost: N^2 x N rays for N elements, plus one exact form factor per touching pair. Pairs
//   that face away from each other give exactly 0, with no rays; pairs whose input polygons
//   no third polygon can come between (a conservative test on the input polygons,
//   core/occlusion.h, shared with the scene analysis; all pairs of a convex room) skip
//   their shadow rays (V = 1), unless --effects all asks for every ray (the touching pairs
//   keep their exact value then too). Random numbers keyed by (seed, i, j).
//
// strategy=hemisphere. N rays from element i: origins uniform by area on A_i, directions
//   cosine-weighted (pdf cos(theta) / pi), so the first element hit is j with probability
//   exactly F_ij:
//
//     F_ij ~ hits_j / N,     standard error sqrt(F_ij (1 - F_ij) / N)   (binomial).
//
//   A whole row costs N rays, and the row sums to 1 minus the fractions of rays that escape
//   (open scenes) or that hit the BACK of a one-sided surface (those are absorbed there:
//   a back side receives nothing). Random numbers keyed by (seed, i).
//
// Parameters:
//   strategy  pairs | hemisphere (default hemisphere)
//   samples   N: point pairs per element pair (pairs) or rays per element (hemisphere); >= 1
//   seed      0 (default): the run's seed (RunContext::seed, the --seed of the driver);
//             any other value: that seed, whatever the run's seed.
// Same seed, same numbers bit for bit, whatever the thread count: every row (hemisphere) or
// pair (pairs) draws from its own counter-based generator and sums in a fixed order.
//
// Embree: one scene of all elements (embree_scene.h: quads, recentred single-precision
// vertices, ray origins offset 1e-5 x scene diameter along the normal). Rows are computed in
// parallel by FormFactorMatrix (TBB); computeRow sets FTZ/DAZ on its thread for its
// duration. statistics() (run.json): rays traced, the fraction of hemisphere rays absorbed by
// back faces, the fraction that escaped, and for pairs the shadow rays and the fraction of
// them blocked, the touching pairs taken exactly and those with the control variate. Counters are per kernel instance (atomics); no global state.
//
// References: M. F. Cohen and J. R. Wallace, Radiosity and Realistic Image Synthesis
// (Academic Press 1993), chapter 4 (form-factor integration, Monte Carlo and ray casting);
// P. Dutre, P. Bekaert and K. Bala, Advanced Global Illumination (2nd ed., A K Peters 2006),
// chapters 3 and 6 (Monte Carlo integration, variance, stochastic radiosity).
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <vector>

#include "core/form_factor_math.h"
#include "core/geometry.h"
#include "core/random.h"
#include "core/stages.h"
#include "core/occlusion.h"
#include "core/services.h"
#include "formfactors/embree_scene.h"

namespace rad {

namespace {

// 32 random bits as a uniform in [0, 1).
inline double uniform32(Rng& rng) { return double(rng.nextUint()) * 0x1.0p-32; }

}  // namespace

class MonteCarloFormFactors final : public FormFactorKernel {
public:
    // strategy=pairs reads the pair table (hemisphere rays do not: they are handed it unread).
    static constexpr FormFactorTraits kTraits{.occlusion = OcclusionUse::Pairs};

    enum class Strategy { Pairs, Hemisphere };

    explicit MonteCarloFormFactors(const Params& params)
        : strategy_(params.word("strategy") == "pairs" ? Strategy::Pairs : Strategy::Hemisphere),
          samples_(std::uint64_t(params.integer("samples"))),
          seed_(std::uint64_t(params.integer("seed"))) {}

    void prepare(const Mesh& mesh, const RunContext& context) override {
        // The run's shared Embree scene (core/services.h) when there is one, else our own.
        owned_scene_.reset();
        if (context.services) {
            scene_ = &context.services->rays();
        } else {
            owned_scene_ = std::make_unique<EmbreeScene>(mesh);
            scene_ = owned_scene_.get();
        }
        const std::size_t n = mesh.size();
        elements_.clear();
        elements_.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
            const Element& e = mesh.elements[i];
            const std::vector<Vec3> polygon = mesh.polygon(i);
            Vec3 lower = polygon.front(), upper = polygon.front();
            for (const Vec3& v : polygon) lower = glm::min(lower, v), upper = glm::max(upper, v);
            elements_.push_back({ElementSampler(polygon), Frame(e.normal), polygon, e.normal, e.area, e.polygon, lower,
                                 upper, polygonDiameter(polygon)});
        }
        polygon_count_ = mesh.polygons.size();
        occlusion_ = nullptr;
        owned_occlusion_.reset();
        if (strategy_ == Strategy::Pairs) {
            // Which input-polygon pairs might a third polygon block? The others need no rays
            // (unless --effects all asks for them), and their touching pairs are exact. The
            // table's rows are made as the rows of F read them.
            if (!context.occlusion) owned_occlusion_ = std::make_unique<OcclusionAnalysis>(mesh);
            occlusion_ = context.occlusion ? context.occlusion : owned_occlusion_.get();
            trace_every_pair_ = context.full_computation;
        }
        for (auto* counter : {&rays_, &back_hits_, &escaped_, &shadow_rays_, &shadow_blocked_, &point_pairs_, &exact_pairs_,
                             &controlled_pairs_})
            counter->store(0);
        context.throwIfCancelled();
    }

    void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const override {
        const FlushDenormalsGuard guard;
        const std::uint64_t seed = seed_ != 0 ? seed_ : context.seed;
        if (strategy_ == Strategy::Hemisphere) hemisphereRow(i, row, seed, context);
        else pairsRow(i, row, seed, context);
    }

    bool accountsForOcclusion() const override { return true; }

    nlohmann::json statistics() const override {
        nlohmann::json s;
        s["strategy"] = strategy_ == Strategy::Pairs ? "pairs" : "hemisphere";
        s["samples"] = samples_;
        const double rays = double(rays_.load()), shadow = double(shadow_rays_.load());
        s["rays"] = rays_.load() + shadow_rays_.load();
        if (strategy_ == Strategy::Hemisphere) {
            s["hemisphere_rays"] = rays_.load();
            s["back_face_hits"] = back_hits_.load();
            s["back_face_fraction"] = rays > 0 ? double(back_hits_.load()) / rays : 0.0;
            s["escaped_fraction"] = rays > 0 ? double(escaped_.load()) / rays : 0.0;
        } else {
            s["point_pairs"] = point_pairs_.load();
            s["shadow_rays"] = shadow_rays_.load();
            s["blocked_fraction"] = shadow > 0 ? double(shadow_blocked_.load()) / shadow : 0.0;
            s["exact_touching_pairs"] = exact_pairs_.load();
            s["controlled_touching_pairs"] = controlled_pairs_.load();
        }
        return s;
    }

private:
    static constexpr std::size_t kPacket = 16;

    struct ElementData {
        ElementSampler sampler;
        Frame frame;
        std::vector<Vec3> polygon;
        Vec3 normal;
        double area;
        int polygon_id;
        Vec3 lower, upper;  // the polygon's bounding box
        double diameter;    // polygonDiameter(polygon)
    };

    // ---- hemisphere: one row from N cosine-weighted rays, traced in packets of 16 ---------
    void hemisphereRow(std::size_t i, std::span<double> row, std::uint64_t seed, const RunContext& context) const {
        const ElementData& e = elements_[i];
        const Vec3 lift = e.normal * scene_->offset();
        Rng rng(seed, i);
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        alignas(64) RTCRayHit16 packet;
        alignas(64) int valid[kPacket];
        std::vector<std::uint32_t> hits(row.size(), 0);
        std::uint64_t back = 0, escaped = 0;
        for (std::uint64_t done = 0; done < samples_; done += kPacket) {
            if ((done & 0x3FFF) == 0) context.throwIfCancelled();
            const std::size_t count = std::size_t(std::min<std::uint64_t>(kPacket, samples_ - done));
            for (std::size_t k = 0; k < kPacket; ++k) {
                valid[k] = k < count ? -1 : 0;
                if (k >= count) continue;
                const double u1 = uniform32(rng), u2 = uniform32(rng);
                const auto o = scene_->toLocal(e.sampler.sample(u1, u2) + lift);
                const Vec3 d = cosineDirectionByRejection(e.frame, [&] { return uniform32(rng); });
                RTCRay16& r = packet.ray;
                r.org_x[k] = o[0], r.org_y[k] = o[1], r.org_z[k] = o[2];
                r.dir_x[k] = float(d.x), r.dir_y[k] = float(d.y), r.dir_z[k] = float(d.z);
                r.tnear[k] = 0.0f, r.tfar[k] = std::numeric_limits<float>::infinity(), r.time[k] = 0.0f;
                r.mask[k] = 0xFFFFFFFFu, r.id[k] = 0, r.flags[k] = 0;
                packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, scene_->handle(), &ctx, &packet);
            for (std::size_t k = 0; k < count; ++k) {
                if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
                    ++escaped;
                    continue;
                }
                const int j = scene_->elementOf(packet.hit.primID[k]);
                const Vec3& nj = elements_[std::size_t(j)].normal;
                const RTCRay16& r = packet.ray;
                if (nj.x * r.dir_x[k] + nj.y * r.dir_y[k] + nj.z * r.dir_z[k] < 0.0) ++hits[std::size_t(j)];
                else ++back;
            }
        }
        const double inv = 1.0 / double(samples_);
        for (std::size_t j = 0; j < row.size(); ++j) row[j] = double(hits[j]) * inv;
        row[i] = 0.0;  // a planar element cannot see itself (guards against a stray self-hit)
        rays_.fetch_add(samples_, std::memory_order_relaxed);
        back_hits_.fetch_add(back, std::memory_order_relaxed);
        escaped_.fetch_add(escaped, std::memory_order_relaxed);
    }

    // ---- pairs: N point pairs per element pair, shadow rays in packets of 16 -------------
    // The point pairs of one element pair are coherent (all run from A_i to A_j), which is
    // where packets pay most. Weights are summed in sample order, so the result does not
    // depend on the packet size.
    void pairsRow(std::size_t i, std::span<double> row, std::uint64_t seed, const RunContext& context) const {
        const ElementData& a = elements_[i];
        const Vec3 shift_a = a.normal * scene_->offset() - scene_->centre();
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        alignas(64) RTCRay16 packet;
        alignas(64) int valid[kPacket];
        alignas(64) std::uint32_t bits[4 * kPacket];
        alignas(64) double u[4][kPacket] = {}, x[3][kPacket] = {}, y[3][kPacket] = {}, weight[kPacket];
        for (std::size_t k = 0; k < kPacket; ++k) {  // the fields no lane changes
            packet.tnear[k] = 0.0f, packet.time[k] = 0.0f;
            packet.mask[k] = 0xFFFFFFFFu, packet.id[k] = 0, packet.flags[k] = 0;
        }
        std::uint64_t shadow = 0, blocked_rays = 0, pairs = 0, exact = 0, controlled = 0;
        for (std::size_t j = 0; j < row.size(); ++j) {
            if ((j & 63) == 0) context.throwIfCancelled();
            if (j == i) continue;
            const ElementData& b = elements_[j];
            if (!anyVertexInFront(b.polygon, a.polygon.front(), a.normal) ||
                !anyVertexInFront(a.polygon, b.polygon.front(), b.normal))
                continue;  // they face away: exactly 0
            const bool may_be_blocked = occlusion_->mayBeBlocked(a.polygon_id, b.polygon_id);
            const bool touch = touching(a, b);
            const double unoccluded = touch ? exactFormFactor(a.polygon, b.polygon) : 0.0;
            if (touch && !may_be_blocked) {
                row[j] = unoccluded;  // nothing can block: F is the exact one, no rays
                ++exact;
                continue;
            }
            const bool need_rays = trace_every_pair_ || may_be_blocked;
            const Vec3 shift_b = b.normal * scene_->offset() - scene_->centre();
            Rng rng(seed, i, j);
            double visible = 0.0, hidden = 0.0;  // sum_k V_k w_k and sum_k (1 - V_k) w_k
            for (std::uint64_t done = 0; done < samples_; done += kPacket) {
                const std::size_t count = std::size_t(std::min<std::uint64_t>(kPacket, samples_ - done));
                // 1. The point pairs: four uniforms per pair, drawn in order (u1 u2 u3 u4 of
                //    pair 0, then of pair 1, ...), x_k = sample_A_i(u1, u2), y_k = sample_A_j(u3, u4).
                rng.fill(bits, 4 * count);
                for (std::size_t k = 0; k < count; ++k)
                    for (std::size_t m = 0; m < 4; ++m) u[m][k] = double(bits[4 * k + m]) * 0x1.0p-32;
                a.sampler.sample(u[0], u[1], count, x[0], x[1], x[2]);
                b.sampler.sample(u[2], u[3], count, y[0], y[1], y[2]);
                // 2. Weights cos cos / (pi r^2) (d = y - x unnormalised: cx cy / (pi r^4)) and
                //    the shadow rays of the pairs that face each other, all lanes at once.
#pragma omp simd
                for (std::size_t k = 0; k < kPacket; ++k) {
                    const double dx = y[0][k] - x[0][k], dy = y[1][k] - x[1][k], dz = y[2][k] - x[2][k];
                    const double cx = a.normal.x * dx + a.normal.y * dy + a.normal.z * dz;
                    const double cy = -(b.normal.x * dx + b.normal.y * dy + b.normal.z * dz);
                    const double r2 = dx * dx + dy * dy + dz * dz;
                    const bool front = k < count && cx > 0.0 && cy > 0.0 && r2 > 0.0;
                    weight[k] = front ? cx * cy / (std::numbers::pi * r2 * r2) : 0.0;
                    valid[k] = front && need_rays ? -1 : 0;
                    // Ends lifted off both surfaces, in the scene's recentred frame.
                    const double from_x = x[0][k] + shift_a.x, from_y = x[1][k] + shift_a.y, from_z = x[2][k] + shift_a.z;
                    packet.org_x[k] = float(from_x), packet.org_y[k] = float(from_y), packet.org_z[k] = float(from_z);
                    packet.dir_x[k] = float(y[0][k] + shift_b.x - from_x);
                    packet.dir_y[k] = float(y[1][k] + shift_b.y - from_y);
                    packet.dir_z[k] = float(y[2][k] + shift_b.z - from_z);
                    packet.tfar[k] = 1.0f;
                }
                std::size_t traced = 0;
                for (std::size_t k = 0; k < count; ++k) traced += valid[k] != 0;
                if (traced > 0) {
                    rtcOccluded16(valid, scene_->handle(), &ctx, &packet);
                    shadow += traced;
                }
                // 3. The weights of the visible and of the blocked pairs, summed in sample order.
                for (std::size_t k = 0; k < count; ++k) {
                    const bool blocked = valid[k] && packet.tfar[k] < 0.0f;  // Embree sets tfar = -inf when blocked
                    blocked_rays += blocked;
                    (blocked ? hidden : visible) += weight[k];
                }
            }
            pairs += samples_;
            if (touch) {
                // F_ij ~ F_ij^exact - A_j/N sum_k (1 - V_k) w_k, kept >= 0 (the control variate).
                row[j] = std::max(0.0, unoccluded - hidden * b.area / double(samples_));
                ++controlled;
            } else {
                row[j] = visible * b.area / double(samples_);  // F_ij ~ A_j/N sum_k V_k w_k
            }
        }
        shadow_rays_.fetch_add(shadow, std::memory_order_relaxed);
        shadow_blocked_.fetch_add(blocked_rays, std::memory_order_relaxed);
        point_pairs_.fetch_add(pairs, std::memory_order_relaxed);
        exact_pairs_.fetch_add(exact, std::memory_order_relaxed);
        controlled_pairs_.fetch_add(controlled, std::memory_order_relaxed);
    }

    // Do two elements touch: does an edge of one meet the other, closed, polygon (within
    // 1e-9 of the pair's size)? A shared edge or corner, a vertex on the other's edge, and
    // also an edge that runs across the other's face: a block's bottom edge on a floor
    // element it stands on. Every such pair has w ~ 1/r^2 somewhere on the contact.
    static bool touching(const ElementData& a, const ElementData& b) {
        const double tolerance = 1e-9 * std::max(a.diameter, b.diameter);
        // Bounding boxes apart by more than the tolerance: no contact (most pairs, at once).
        for (int c = 0; c < 3; ++c)
            if (a.lower[c] > b.upper[c] + tolerance || b.lower[c] > a.upper[c] + tolerance) return false;
        return edgeMeetsPolygon(a.polygon, b, tolerance) || edgeMeetsPolygon(b.polygon, a, tolerance);
    }
    static bool edgeMeetsPolygon(const std::vector<Vec3>& edges, const ElementData& face, double tolerance) {
        const std::vector<Vec3>& polygon = face.polygon;
        for (std::size_t e = 0; e < edges.size(); ++e) {
            const Vec3 p = edges[e], q = edges[(e + 1) % edges.size()];
            // The part s in [s0, s1] of p + s (q - p) that satisfies every constraint
            // f(s) = f(0) + s (f(1) - f(0)) >= 0: first within `tolerance` of the face's plane
            // (both sides of it), then inside each edge's inward half-plane (Cyrus-Beck).
            double s0 = 0.0, s1 = 1.0;
            auto keep = [&](double f_p, double f_q) {
                if (f_p < 0.0 && f_q < 0.0) s1 = -1.0;                      // all outside
                else if (f_p < 0.0) s0 = std::max(s0, f_p / (f_p - f_q));  // enters here
                else if (f_q < 0.0) s1 = std::min(s1, f_p / (f_p - f_q));  // leaves here
            };
            const double height_p = glm::dot(face.normal, p - polygon.front());
            const double height_q = glm::dot(face.normal, q - polygon.front());
            keep(tolerance - height_p, tolerance - height_q);  // height <= tolerance
            keep(tolerance + height_p, tolerance + height_q);  // height >= -tolerance
            for (std::size_t k = 0; k < polygon.size() && s0 <= s1; ++k) {
                const Vec3 inward = glm::cross(face.normal, polygon[(k + 1) % polygon.size()] - polygon[k]);
                const double length = glm::length(inward);
                if (length <= 0.0) continue;
                keep(glm::dot(inward, p - polygon[k]) / length + tolerance, glm::dot(inward, q - polygon[k]) / length + tolerance);
            }
            if (s0 <= s1) return true;
        }
        return false;
    }

    Strategy strategy_;
    std::uint64_t samples_, seed_;
    const EmbreeScene* scene_ = nullptr;
    std::unique_ptr<EmbreeScene> owned_scene_;
    std::vector<ElementData> elements_;
    // (pairs) May a third polygon block a pair of polygons? The driver's analysis, or our own.
    const OcclusionAnalysis* occlusion_ = nullptr;
    std::unique_ptr<OcclusionAnalysis> owned_occlusion_;
    bool trace_every_pair_ = false;  // --effects all: rays for the pairs nothing can block too
    std::size_t polygon_count_ = 0;
    mutable std::atomic<std::uint64_t> rays_{0}, back_hits_{0}, escaped_{0}, shadow_rays_{0}, shadow_blocked_{0},
        point_pairs_{0}, exact_pairs_{0}, controlled_pairs_{0};
};

}  // namespace rad

RAD_REGISTER_FORM_FACTORS(
    rad::MonteCarloFormFactors, "montecarlo",
    "Monte Carlo form factors with occlusion (Embree rays): point pairs or cosine-weighted hemisphere rays",
    std::vector<rad::ParamSpec>{
        rad::ParamSpec::word("strategy", "hemisphere", {"pairs", "hemisphere"},
                             "pairs: N point pairs + shadow ray per element pair; hemisphere: N cosine rays per element"),
        rad::ParamSpec::integer("samples", 256, 1, std::int64_t(1) << 40,
                                "point pairs per element pair (pairs) or rays per element (hemisphere)"),
        rad::ParamSpec::integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max(),
                                "0: the run's seed; otherwise this seed")})
