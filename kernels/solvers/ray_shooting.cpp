#include "solvers/ray_shooting.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/random.h"
#include "core/services.h"
#include "solvers/solver_support.h"

namespace rad {

namespace {

constexpr std::size_t kPacket = 16;

inline double uniform32(Rng& rng) { return double(rng.nextUint()) * 0x1.0p-32; }

}  // namespace

Rgb RayBatch::variance(std::size_t j) const {
    Rgb v;
    const double r = double(std::max<std::uint64_t>(rays, 1));
    for (int c = 0; c < 3; ++c) v[c] = std::max(0.0, squares[j][c] - received[j][c] * received[j][c] / r);  // Q - S^2 / R
    return v;
}

RayShooter::RayShooter(const Mesh& mesh, const EmbreeScene& scene) : mesh_(mesh), scene_(scene) {
    samplers_.reserve(mesh.size());
    frames_.reserve(mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        samplers_.emplace_back(mesh.polygon(i));
        frames_.emplace_back(mesh.elements[i].normal);
    }
    // Only the frame of each element is read per ray (its normal is frames_[i].n): a small table.
    receives_.reserve(mesh.size());
    for (const Element& e : mesh.elements) receives_.push_back(e.reflectance / e.area);  // rho_j / A_j
}

std::vector<ParamSpec> stochasticSolverParams(std::int64_t rays, double tolerance, std::int64_t max_iterations,
                                              const std::string& rays_doc) {
    auto specs = iterativeSolverParams();
    for (ParamSpec& spec : specs) {
        if (spec.name == "tolerance") spec.default_value = tolerance;
        if (spec.name == "max_iterations") spec.default_value = max_iterations;
    }
    specs.push_back(ParamSpec::integer("rays", rays, 1, std::int64_t(1) << 34, rays_doc));
    specs.push_back(ParamSpec::integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max(),
                                       "0: the run's seed (--seed); any other value: that seed"));
    return specs;
}

const EmbreeScene& sharedRays(const RadiositySystem& system, std::unique_ptr<EmbreeScene>& own) {
    if (system.services) return system.services->rays();
    if (!own) own = std::make_unique<EmbreeScene>(system.mesh);
    return *own;
}

std::vector<Rgb> standardErrors(const std::vector<Rgb>& variance, double scale) {
    std::vector<Rgb> out(variance.size());
    for (std::size_t j = 0; j < variance.size(); ++j)
        for (int c = 0; c < 3; ++c) out[j][c] = std::sqrt(variance[j][c]) * scale;
    return out;
}

std::uint64_t stochasticSeed(const RunContext& context, std::int64_t seed_parameter) {
    return seed_parameter != 0 ? std::uint64_t(seed_parameter) : context.seed;
}

template <class Pick>
void RayShooter::trace(std::uint64_t first_ray, std::uint64_t rays, std::uint64_t seed, std::uint64_t stream,
                       const RunContext& context, Pick pick, std::vector<std::int32_t>& sources,
                       std::vector<std::int32_t>& targets) const {
    // Rays first_ray .. first_ray + rays - 1 (first_ray a multiple of kBlockRays) into slots 0 ..
    sources.resize(rays);
    targets.resize(rays);
    const std::size_t first_block = std::size_t(first_ray / kBlockRays);
    const std::size_t blocks = std::size_t((rays + kBlockRays - 1) / kBlockRays);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const auto& range) {
        const FlushDenormalsGuard guard;
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        alignas(64) RTCRayHit16 packet;
        alignas(64) int valid[kPacket];
        for (std::size_t block = range.begin(); block != range.end(); ++block) {
            context.throwIfCancelled();
            Rng rng(seed, stream, first_block + block);  // one stream per block, whatever the thread
            const std::uint64_t first = std::uint64_t(block) * kBlockRays;
            const std::uint64_t end = std::min<std::uint64_t>(rays, first + kBlockRays);
            for (std::uint64_t done = first; done < end; done += kPacket) {
                const std::size_t count = std::size_t(std::min<std::uint64_t>(kPacket, end - done));
                for (std::size_t k = 0; k < kPacket; ++k) {
                    valid[k] = k < count ? -1 : 0;
                    if (k >= count) continue;
                    // Source i with probability P_i / P, a uniform point on A_i, a cosine direction.
                    const std::size_t i = pick(uniform32(rng));
                    sources[done + k] = std::int32_t(i);
                    const double u1 = uniform32(rng), u2 = uniform32(rng);
                    const Vec3 lift = frames_[i].n * scene_.offset();
                    const auto o = scene_.toLocal(samplers_[i].sample(u1, u2) + lift);
                    const Vec3 d = cosineDirectionByRejection(frames_[i], [&] { return uniform32(rng); });
                    RTCRay16& r = packet.ray;
                    r.org_x[k] = o[0], r.org_y[k] = o[1], r.org_z[k] = o[2];
                    r.dir_x[k] = float(d.x), r.dir_y[k] = float(d.y), r.dir_z[k] = float(d.z);
                    r.tnear[k] = 0.0f, r.tfar[k] = std::numeric_limits<float>::infinity(), r.time[k] = 0.0f;
                    r.mask[k] = 0xFFFFFFFFu, r.id[k] = 0, r.flags[k] = 0;
                    packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                    packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
                }
                rtcIntersect16(valid, scene_.handle(), &ctx, &packet);
                for (std::size_t k = 0; k < count; ++k) {
                    std::int32_t hit = -1;
                    if (packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
                        const int j = scene_.elementOf(packet.hit.primID[k]);
                        const Vec3& nj = frames_[std::size_t(j)].n;
                        const RTCRay16& r = packet.ray;
                        // Front side: the ray comes against the normal; a back side absorbs.
                        if (nj.x * r.dir_x[k] + nj.y * r.dir_y[k] + nj.z * r.dir_z[k] < 0.0 &&
                            std::size_t(j) != std::size_t(sources[done + k]))
                            hit = j;
                    }
                    targets[done + k] = hit;
                }
            }
        }
    });
    traced_ += rays;
}

void RayShooter::accumulate(const std::vector<Rgb>& power, double total, std::uint64_t rays,
                            const std::vector<std::int32_t>& sources, const std::vector<std::int32_t>& targets,
                            RayBatch& out) const {
    // What one ray from i carries, per channel: (P / R) Phi_i / P_i (the source's colour).
    const double per_ray = total / double(rays);
    carried_.resize(power.size());
    for (std::size_t i = 0; i < power.size(); ++i) {
        const double p_i = power[i].r + power[i].g + power[i].b;
        carried_[i] = p_i > 0.0 ? power[i] * (per_ray / p_i) : Rgb(0.0);
    }
    // In ray order, on one thread: the sums do not depend on how the rays were traced.
    for (std::size_t k = 0; k < targets.size(); ++k) {
        const std::int32_t j = targets[k];
        if (j < 0) continue;
        const Rgb& carried = carried_[power.size() == 1 ? 0 : std::size_t(sources[k])];
        const Rgb x = receives_[std::size_t(j)] * carried;  // rho_j (P/R) (Phi_i/P_i) / A_j
        out.received[std::size_t(j)] += x;
        out.squares[std::size_t(j)] += x * x;
        ++out.hits;
    }
}

void RayShooter::shoot(const std::vector<Rgb>& power, std::uint64_t rays, std::uint64_t seed, std::uint64_t stream,
                       const RunContext& context, RayBatch& out) const {
    const std::size_t n = mesh_.size();
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) total += std::max(0.0, power[i].r + power[i].g + power[i].b);
    if (!(total > 0.0) || rays == 0) {
        out.received.assign(n, Rgb(0.0));
        out.squares.assign(n, Rgb(0.0));
        out.rays = 0, out.hits = 0;
        return;
    }
    // Sources by Walker's alias method (Vose's construction): O(1) a ray, one uniform, where a
    // binary search of the cumulative powers cost as much as the ray itself.
    buildAliasTable(power, total);
    auto pick = [this, n](double u) {
        const double x = u * double(n);
        const std::size_t cell = std::min(std::size_t(x), n - 1);
        return x - double(cell) < alias_probability_[cell] ? cell : std::size_t(alias_[cell]);
    };
    run(rays, seed, stream, context, pick, power, total, out);
}

template <class Pick>
void RayShooter::run(std::uint64_t rays, std::uint64_t seed, std::uint64_t stream, const RunContext& context,
                     Pick pick, const std::vector<Rgb>& power, double total, RayBatch& out) const {
    out.received.assign(mesh_.size(), Rgb(0.0));
    out.squares.assign(mesh_.size(), Rgb(0.0));
    out.rays = rays;
    out.hits = 0;
    // In chunks of kChunkRays, so that the per-ray table stays small whatever `rays` is.
    for (std::uint64_t first = 0; first < rays; first += kChunkRays) {
        const std::uint64_t count = std::min<std::uint64_t>(kChunkRays, rays - first);
        trace(first, count, seed, stream, context, pick, sources_, targets_);
        accumulate(power, total, rays, sources_, targets_, out);
    }
}

void RayShooter::buildAliasTable(const std::vector<Rgb>& power, double total) const {
    // Cell k holds element k with probability alias_probability_[k], else alias_[k]; each
    // element's cells add up to n P_i / P, i.e. probability P_i / P.
    const std::size_t n = power.size();
    alias_probability_.assign(n, 0.0);
    alias_.assign(n, 0);
    std::vector<double> scaled(n);
    std::vector<std::int32_t> small, large;
    std::size_t strongest = 0;
    for (std::size_t i = 0; i < n; ++i) {
        scaled[i] = std::max(0.0, power[i].r + power[i].g + power[i].b) * double(n) / total;
        if (scaled[i] > scaled[strongest]) strongest = i;
        (scaled[i] < 1.0 ? small : large).push_back(std::int32_t(i));
    }
    while (!small.empty() && !large.empty()) {
        const std::int32_t s = small.back(), l = large.back();
        small.pop_back();
        alias_probability_[std::size_t(s)] = scaled[std::size_t(s)];
        alias_[std::size_t(s)] = l;
        scaled[std::size_t(l)] -= 1.0 - scaled[std::size_t(s)];
        if (scaled[std::size_t(l)] < 1.0) {
            large.pop_back();
            small.push_back(l);
        }
    }
    // What rounding leaves is (almost) exactly 1; an element of no power never becomes a source.
    for (const std::int32_t l : large) alias_probability_[std::size_t(l)] = 1.0, alias_[std::size_t(l)] = l;
    for (const std::int32_t s : small) {
        const bool has_power = power[std::size_t(s)].r + power[std::size_t(s)].g + power[std::size_t(s)].b > 0.0;
        alias_probability_[std::size_t(s)] = has_power ? 1.0 : 0.0;
        alias_[std::size_t(s)] = has_power ? s : std::int32_t(strongest);
    }
}

void RayShooter::shootFrom(std::size_t source, const Rgb& power, std::uint64_t rays, std::uint64_t seed,
                           std::uint64_t stream, const RunContext& context, RayBatch& out) const {
    const double total = power.r + power.g + power.b;
    if (!(total > 0.0) || rays == 0) {
        out.received.assign(mesh_.size(), Rgb(0.0));
        out.squares.assign(mesh_.size(), Rgb(0.0));
        out.rays = 0, out.hits = 0;
        return;
    }
    run(rays, seed, stream, context, [source](double) { return source; }, std::vector<Rgb>{power}, total, out);
}

}  // namespace rad
