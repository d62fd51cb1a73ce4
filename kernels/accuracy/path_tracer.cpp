// The reference path tracer (accuracy/path_tracer.h): the radiosity B(x) of the continuous
// scene at points, by diffuse path tracing with next-event estimation on Embree 3. It shares
// only the geometry with the radiosity pipeline (the input polygons, as the `none` mesher
// lists them): no form factors, no mesh refinement, no linear system.
//
// ---- The estimator -------------------------------------------------------------------------
// The radiosity equation of the continuous scene, at a point x with reflectance rho(x):
//   B(x) = E(x) + rho(x) G(x),   G(x) = integral_scene B(y) K(x, y) V(x, y) dA_y,
//   K(x, y) = cos_x cos_y / (pi r^2)        (the point-to-point form-factor kernel)
// is split by what y sends: G = G_E + G_R, G_E gathering E(y) (light straight from the
// emitters), G_R gathering rho(y) G(y) (light the scene reflects).
//
//   G_E: two estimates of the same integral, combined with the balance heuristic (Veach 1997,
//        section 9.2). (a) Next-event estimation: an emitting polygon j chosen with probability
//        P_j = power_j / total power (power = area x the sum of E's channels), a point y
//        uniform on it, a shadow ray x -> y: density p_E(y) = P_j / A_j. (b) The cosine ray
//        of G_R below, when its first hit y is the front of an emitter: density (in area)
//        p_R(y) = K(x, y). Each strategy's sample, with the weight p_s / (p_E + p_R), gives
//            f / (p_E + p_R) = E(y) p_R(y) / (p_E(y) + p_R(y)),   f = E(y) K(x, y) V,
//        so each term is at most E(y): the estimate stays bounded where K is not. (Pure
//        next-event estimation has INFINITE variance in the area mean of a surface that
//        shares an edge with an emitter, as the floor of scenes/cube_room does with its walls:
//        K grows like 1/r^2 there, and the second moment like 1/h^2 at a distance h from the
//        edge, which does not integrate. The cosine ray has no such trouble there, and the
//        balance heuristic hands it that region.) Emitters are one-sided: cos_y =
//        dot(n_y, x - y) / r > 0, and cos_x > 0.
//   G_R: one cosine-weighted ray from x (pdf cos_x / pi, so the estimate of an integral of
//        g(y) K dA_y is g(y) at the first hit). A hit on the FRONT of y (dot(direction, n_y) < 0)
//        continues the path with throughput *= rho(y) and estimates G(y) there the same way,
//        recursively; a back-face hit or a miss ends it with 0 (a back side receives nothing).
//        Russian roulette from the 3rd bounce on: the path goes on with probability
//        q = clamp(max channel of the throughput, 0.05, 1), and its throughput is divided by q.
//        A path stops after at most N_max bounces, counted as truncated: N_max = ln(1e-12) /
//        ln(rho_max) (rho_max: the scene's largest reflectance), at least 1000 and at most 10^6,
//        so that a path reaches it with probability below about rho_max^N_max = 1e-12 (the
//        truncation bias). A fixed cap of 1000 would bias a furnace with rho = 0.999 (B = 1000)
//        to 632 = (1 - 0.999^1000) / 0.001. The upper bound guards against rho = 1 in a closed
//        room, where B is infinite; a path checks the cancel token every 65536 bounces.
// On a surface with rho = 0, B = E exactly: no paths, standard error 0.
// All three channels travel together (RGB throughput). Unbiased, apart from the truncation.
//
// ---- What computeReference estimates --------------------------------------------------------
// Area means B_S = (1/A_S) integral_S B(x) dA of every surface, and B_F of every face of a
//   surface of several faces (core/faces.h), each a region of its own (regions 0..S-1 are the
//   surfaces, S.. the faces; a surface of one face gives its face its own values, no paths):
//   points uniform over the region's area (a polygon
//   by area, then a point uniform in it), one path estimate of B(x) each; their mean and its
//   standard error (sample standard deviation / sqrt(n), per channel). The points are
//   stratified: each chunk of 1024 paths is a jittered 32 x 32 grid over (u1, u2), u1 choosing
//   the polygon by area and, rescaled, the point along it; that makes the quoted standard error
//   conservative (it counts the variation of B over the surface, which stratification mostly
//   removes from the actual error). Rounds: every surface gets min_paths_per_surface paths
//   (whole chunks), then each round doubles the paths of the surfaces whose relative standard
//   error SE/mean is above target_relative_error in some channel (channels with a mean below
//   1e-12 of the scene's largest are not judged), up to max_paths_per_surface.
// Probes: probes_per_surface points of each surface of non-zero area, a jittered grid over
//   (u1, u2) as above, from the seed; paths_per_probe path estimates of B at each.
//
// ---- Determinism ----------------------------------------------------------------------------
// Same seed, same bits, whatever options.threads: the work is cut into chunks of 1024 paths
// (the last chunk of a probe may be shorter); chunk c of region s draws from Rng(seed, s, c),
// chunk c of probe p from Rng(seed, 2^40 + p, c), the probe points of surface s from
// Rng(seed, 2^41 + s). Each chunk keeps its own mean and sum of squared deviations; they are
// combined in chunk order (Chan, Golub & LeVeque 1979) after the parallel loop. Which surfaces
// get more paths depends only on those combined values.
//
// Geometry: Embree single precision, through formfactors/embree_scene.h (recentred vertices,
// ray origins lifted by offset() along the normal, shadow rays ending offset() above the
// emitter). A hit point is put back onto its polygon's plane in double precision before the
// next ray leaves it.
//
// References: J. T. Kajiya, "The rendering equation", SIGGRAPH 1986; E. Veach, Robust Monte
// Carlo Methods for Light Transport Simulation (PhD thesis, Stanford 1997), chapters 9-10;
// P. Dutre, P. Bekaert and K. Bala, Advanced Global Illumination (2nd ed. 2006), chapters 3-5.
#include "accuracy/path_tracer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/driver.h"
#include "core/faces.h"
#include "core/random.h"
#include "core/stages.h"
#include "formfactors/embree_scene.h"

namespace rad {

namespace {

constexpr long kChunkPaths = 1024;      // paths per chunk, the unit of work and of random streams
constexpr int kChunkGrid = 32;          // 32 x 32 jittered strata per area-mean chunk
constexpr int kRouletteFromBounce = 3;  // Russian roulette from this bounce on
constexpr long kMinBounceCap = 1000;    // N_max: at least this many bounces before truncating,
constexpr long kMaxBounceCap = 1000000; // and at most this many (rho = 1 in a closed room never ends)
constexpr double kTruncationProbability = 1e-12;  // rho_max^N_max
constexpr double kMinSurvival = 0.05;   // q >= 0.05: no path weight above 20x
constexpr std::uint64_t kProbePathStream = std::uint64_t(1) << 40;
constexpr std::uint64_t kProbePlacementStream = std::uint64_t(2) << 40;
constexpr const char* kMethod = "path tracing (next-event estimation, Russian roulette)";
constexpr const char* kEstimator =
    "B(x) = E(x) + rho(x) G(x); G_E by next-event estimation (emitter by power, point uniform) and by the "
    "cosine ray's emitter hits, combined with the balance heuristic; G_R by one cosine-weighted ray per "
    "bounce; Russian roulette from bounce 3 (q = clamp(max throughput, 0.05, 1)); at most "
    "ln(1e-12) / ln(rho_max) bounces (within [1000, 10^6]); area means from stratified points, "
    "standard error = sample std / sqrt(n)";

double maxChannel(const Rgb& v) { return std::max({v.x, v.y, v.z}); }
double channelSum(const Rgb& v) { return v.x + v.y + v.z; }

// The ray counts of some paths (integers: their sum does not depend on the order).
struct PathStatistics {
    std::uint64_t rays = 0;        // cosine rays + shadow rays
    std::uint64_t escaped = 0;     // cosine rays that hit nothing
    std::uint64_t back_faces = 0;  // cosine rays that hit the back of a polygon
    std::uint64_t truncated = 0;   // paths stopped by the bounce cap
    void add(const PathStatistics& o) {
        rays += o.rays, escaped += o.escaped, back_faces += o.back_faces, truncated += o.truncated;
    }
};

// Mean and sum of squared deviations of a stream of RGB samples (Welford), combinable in a
// fixed order (Chan et al.).
struct RunningMean {
    long count = 0;
    Rgb mean{0.0}, squared_deviations{0.0};

    void add(const Rgb& sample) {
        ++count;
        const Rgb delta = sample - mean;
        mean += delta / double(count);                  // mean_n = mean_n-1 + (x - mean_n-1) / n
        squared_deviations += delta * (sample - mean);  // M2_n = M2_n-1 + (x - mean_n-1)(x - mean_n)
    }
    void add(const RunningMean& other) {
        if (other.count == 0) return;
        if (count == 0) {
            *this = other;
            return;
        }
        const double n_a = double(count), n_b = double(other.count), n = n_a + n_b;
        const Rgb delta = other.mean - mean;
        mean += delta * (n_b / n);                                           // pooled mean
        squared_deviations += other.squared_deviations + delta * delta * (n_a * n_b / n);  // pooled M2
        count += other.count;
    }
    // Standard error of the mean: sqrt(M2 / (n - 1)) / sqrt(n).
    Rgb standardError() const {
        if (count < 2) return Rgb(0.0);
        return glm::sqrt(squared_deviations / (double(count - 1) * double(count)));
    }
};

struct ChunkResult {
    RunningMean estimate;
    PathStatistics statistics;
};

// One input polygon as the paths see it.
struct TracedPolygon {
    ElementSampler sampler;
    Frame frame;
    Vec3 normal;           // unit, front side
    Vec3 anchor;           // a vertex: the plane is dot(normal, p - anchor) = 0
    double area;
    int surface;
    Rgb reflectance;       // rho
    Rgb emission;          // E (emitted radiosity)
    double emitter_density;  // p_E on this polygon: P_j / A_j (0: it does not emit)
};

// A region's polygons (a surface, or one face of a surface) and the cumulative distribution of
// their areas.
struct SurfaceArea {
    std::size_t surface = 0;  // the scene's surface it lies on
    int face = -1;            // its face in faces() (-1: the region is a whole surface)
    std::vector<std::size_t> polygons;
    std::vector<double> cdf;  // cumulative area fraction, last = 1
    double area = 0.0;
};

// Index k with cdf[k-1] <= u < cdf[k], and u rescaled to [0, 1) within that interval.
std::size_t pickFromCdf(const std::vector<double>& cdf, double& u) {
    const std::size_t k =
        std::min<std::size_t>(std::size_t(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin()), cdf.size() - 1);
    const double low = k > 0 ? cdf[k - 1] : 0.0, width = cdf[k] - low;
    u = width > 0.0 ? std::clamp((u - low) / width, 0.0, std::nextafter(1.0, 0.0)) : 0.0;
    return k;
}

class PathTracer {
public:
    PathTracer(const Mesh& mesh, const RunContext& context) : embree_(mesh), context_(context) {
        double total_power = 0.0, rho_max = 0.0;
        for (std::size_t id = 0; id < mesh.size(); ++id) {
            const Element& e = mesh.elements[id];
            const std::vector<Vec3> corners = mesh.polygon(id);
            polygons_.push_back({ElementSampler(corners), Frame(e.normal), e.normal, corners.front(), e.area, e.surface,
                                 e.reflectance, e.emission, 0.0});
            rho_max = std::max(rho_max, maxChannel(e.reflectance));
            const double power = e.area * channelSum(e.emission);  // Phi_j = A_j sum_c E_jc
            if (power > 0.0) {
                emitters_.push_back(id);
                emitter_cdf_.push_back(total_power += power);
            }
        }
        // N_max = ln(1e-12) / ln(rho_max), within [1000, 10^6].
        const double bounces = rho_max < 1.0 ? std::log(kTruncationProbability) / std::log(rho_max) : INFINITY;
        bounce_cap_ = long(std::clamp(std::ceil(bounces), double(kMinBounceCap), double(kMaxBounceCap)));
        for (double& c : emitter_cdf_) c /= total_power;
        if (!emitter_cdf_.empty()) emitter_cdf_.back() = 1.0;
        for (std::size_t k = 0; k < emitters_.size(); ++k) {
            TracedPolygon& p = polygons_[emitters_[k]];
            const double probability = p.area * channelSum(p.emission) / total_power;  // P_j
            p.emitter_density = probability / p.area;                                 // p_E = P_j / A_j
        }
        // Regions: the surfaces, then the faces of each surface of several faces.
        faces_ = findFaces(mesh.surfaces, mesh.polygons);
        surfaces_.resize(mesh.surfaces.size());
        for (std::size_t s = 0; s < surfaces_.size(); ++s) surfaces_[s].surface = s;
        std::vector<std::size_t> faces_on(mesh.surfaces.size(), 0);
        for (const Face& f : faces_.faces) ++faces_on[std::size_t(f.surface)];
        std::vector<long> region_of_face(faces_.faces.size(), -1);
        for (std::size_t f = 0; f < faces_.faces.size(); ++f) {
            if (faces_on[std::size_t(faces_.faces[f].surface)] < 2) continue;
            region_of_face[f] = long(surfaces_.size());
            surfaces_.push_back({std::size_t(faces_.faces[f].surface), int(f), {}, {}, 0.0});
        }
        for (std::size_t id = 0; id < polygons_.size(); ++id) {
            auto add = [&](SurfaceArea& s) {
                s.polygons.push_back(id);
                s.cdf.push_back(s.area += polygons_[id].area);
            };
            add(surfaces_[std::size_t(polygons_[id].surface)]);
            const long face_region =
                region_of_face[std::size_t(faces_.face_of_polygon[std::size_t(mesh.elements[id].polygon)])];
            if (face_region >= 0) add(surfaces_[std::size_t(face_region)]);
        }
        for (SurfaceArea& s : surfaces_) {
            for (double& c : s.cdf) c /= s.area;
            if (!s.cdf.empty()) s.cdf.back() = 1.0;
        }
    }

    const std::vector<SurfaceArea>& surfaces() const { return surfaces_; }  // the regions: surfaces, then faces
    const SurfaceFaces& faces() const { return faces_; }
    const TracedPolygon& polygon(std::size_t id) const { return polygons_[id]; }
    long bounceCap() const { return bounce_cap_; }

    // A point uniform by area on surface s from (u1, u2) in [0, 1)^2, and its polygon.
    std::size_t pointOnSurface(std::size_t s, double u1, double u2, Vec3& point) const {
        const SurfaceArea& surface = surfaces_[s];
        const std::size_t id = surface.polygons[pickFromCdf(surface.cdf, u1)];
        point = polygons_[id].sampler.sample(u1, u2);
        return id;
    }

    // One path estimate of B(x) at x on polygon `start`.
    Rgb radiosityAt(std::size_t start, const Vec3& x, Rng& rng, PathStatistics& statistics) const {
        Rgb radiosity = polygons_[start].emission;      // B(x) = E(x) + ...
        Rgb throughput = polygons_[start].reflectance;  // ... rho(x) G(x)
        std::size_t here = start;
        Vec3 point = x;
        for (long bounce = 0; maxChannel(throughput) > 0.0; ++bounce) {
            const TracedPolygon& surface = polygons_[here];
            radiosity += throughput * emitterLight(surface, point, rng, statistics);  // G_E, next-event part

            // G_R: one cosine-weighted ray to the first surface y.
            const Vec3 direction = cosineDirectionByRejection(surface.frame, [&] { return rng.uniform(); });
            const Vec3 origin = point + surface.normal * embree_.offset();
            std::size_t hit_id = 0;
            double distance = 0.0;
            ++statistics.rays;
            if (!firstHit(origin, direction, hit_id, distance)) {
                ++statistics.escaped;
                break;
            }
            const TracedPolygon& hit = polygons_[hit_id];
            const double cos_y = -glm::dot(direction, hit.normal);
            if (!(cos_y > 0.0)) {  // the back of y receives nothing
                ++statistics.back_faces;
                break;
            }
            Vec3 y = origin + direction * distance;
            y -= hit.normal * glm::dot(y - hit.anchor, hit.normal);  // back onto y's plane, in double
            if (hit.emitter_density > 0.0) {  // G_E, cosine-ray part: E(y) p_R / (p_E + p_R)
                const double cos_x = glm::dot(direction, surface.normal);
                const Vec3 d = y - point;
                const double share = cosineShare(cos_x * cos_y, glm::dot(d, d), hit.emitter_density);
                radiosity += throughput * hit.emission * share;
            }
            throughput *= hit.reflectance;  // the reflected part rho(y) G(y), estimated from y on
            if (bounce + 1 >= kRouletteFromBounce) {  // Russian roulette: go on with probability q
                const double survival = std::clamp(maxChannel(throughput), kMinSurvival, 1.0);
                if (rng.uniform() >= survival) break;
                throughput /= survival;
            }
            if (bounce + 1 >= bounce_cap_) {
                ++statistics.truncated;
                break;
            }
            if ((bounce & 0xFFFF) == 0xFFFF) context_.throwIfCancelled();  // a very long path
            here = hit_id;
            point = y;
        }
        return radiosity;
    }

private:
    // The balance-heuristic share of the cosine strategy, p_R / (p_E + p_R), with
    // p_R = K = cos_x cos_y / (pi r^2): cos_x cos_y / (cos_x cos_y + p_E pi r^2).
    static double cosineShare(double cosine_product, double r2, double emitter_density) {
        const double denominator = cosine_product + emitter_density * std::numbers::pi * r2;
        return denominator > 0.0 ? cosine_product / denominator : 1.0;
    }

    // Next-event estimate of the light arriving at x straight from the emitters, weighted:
    // f / (p_E + p_R) = E(y) p_R / (p_E + p_R) for the sampled y, 0 when hidden or facing away.
    Rgb emitterLight(const TracedPolygon& surface, const Vec3& x, Rng& rng, PathStatistics& statistics) const {
        if (emitters_.empty()) return Rgb(0.0);
        double u = rng.uniform();
        const TracedPolygon& emitter = polygons_[emitters_[pickFromCdf(emitter_cdf_, u)]];  // P_j by power
        const double u2 = rng.uniform();
        const Vec3 y = emitter.sampler.sample(u, u2);  // uniform on A_j
        const Vec3 d = y - x;
        const double r2 = glm::dot(d, d);
        const double cos_x = glm::dot(surface.normal, d), cos_y = -glm::dot(emitter.normal, d);  // times r each
        if (!(cos_x > 0.0 && cos_y > 0.0 && r2 > 0.0)) return Rgb(0.0);  // one-sided emitters, front of x
        ++statistics.rays;
        if (!unblocked(x + surface.normal * embree_.offset(), y + emitter.normal * embree_.offset())) return Rgb(0.0);
        return emitter.emission * cosineShare(cos_x * cos_y / r2, r2, emitter.emitter_density);
    }

    // The first polygon a ray meets, and the distance to it.
    bool firstHit(const Vec3& origin, const Vec3& direction, std::size_t& polygon, double& distance) const {
        const auto o = embree_.toLocal(origin);
        RTCRayHit query;
        query.ray.org_x = o[0], query.ray.org_y = o[1], query.ray.org_z = o[2];
        query.ray.dir_x = float(direction.x), query.ray.dir_y = float(direction.y);
        query.ray.dir_z = float(direction.z);
        query.ray.tnear = 0.0f, query.ray.tfar = std::numeric_limits<float>::infinity(), query.ray.time = 0.0f;
        query.ray.mask = 0xFFFFFFFFu, query.ray.id = 0, query.ray.flags = 0;
        query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        rtcIntersect1(embree_.handle(), &context, &query);
        if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
        polygon = std::size_t(embree_.elementOf(query.hit.primID));
        distance = double(query.ray.tfar);
        return true;
    }

    // V(a, b) for two points already lifted off their surfaces.
    bool unblocked(const Vec3& from, const Vec3& to) const {
        const auto o = embree_.toLocal(from), t = embree_.toLocal(to);
        RTCRay ray;
        ray.org_x = o[0], ray.org_y = o[1], ray.org_z = o[2];
        ray.dir_x = t[0] - o[0], ray.dir_y = t[1] - o[1], ray.dir_z = t[2] - o[2];  // unnormalised: y at t = 1
        ray.tnear = 0.0f, ray.tfar = 1.0f, ray.time = 0.0f;
        ray.mask = 0xFFFFFFFFu, ray.id = 0, ray.flags = 0;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        rtcOccluded1(embree_.handle(), &context, &ray);
        return ray.tfar >= 0.0f;  // Embree sets tfar = -inf when something blocks
    }

    EmbreeScene embree_;
    const RunContext& context_;
    long bounce_cap_ = kMinBounceCap;
    std::vector<TracedPolygon> polygons_;
    std::vector<std::size_t> emitters_;  // polygons with power > 0
    std::vector<double> emitter_cdf_;    // cumulative power fraction, last = 1
    std::vector<SurfaceArea> surfaces_;
    SurfaceFaces faces_;
};

// One unit of parallel work: `paths` paths of one surface's area mean (probe < 0) or of one probe.
struct Chunk {
    std::size_t surface = 0;
    long probe = -1;
    std::uint64_t index = 0;  // the substream: chunk `index` of its surface or probe
    long paths = kChunkPaths;
};

struct ProbePoint {
    std::size_t polygon;
    ReferenceProbe probe;
};

void checkOptions(const PathTracerOptions& o) {
    auto fail = [](const std::string& what) { throw UserError("path tracer options: " + what); };
    if (o.threads < 0) fail("threads must be >= 0 (0: every core)");
    if (o.probes_per_surface < 0) fail("probes_per_surface must be >= 0");
    if (o.paths_per_probe < 1) fail("paths_per_probe must be >= 1");
    if (o.min_paths_per_surface < 1) fail("min_paths_per_surface must be >= 1");
    if (o.max_paths_per_surface < o.min_paths_per_surface)
        fail("max_paths_per_surface must be >= min_paths_per_surface");
    if (!(o.target_relative_error >= 0.0 && std::isfinite(o.target_relative_error)))
        fail("target_relative_error must be a finite number >= 0");
}

long chunksFor(long paths) { return (paths + kChunkPaths - 1) / kChunkPaths; }

// The paths of one chunk, from the chunk's own random stream.
ChunkResult traceChunk(const PathTracer& tracer, const Chunk& chunk, const std::vector<ProbePoint>& probe_points,
                       std::uint64_t seed) {
    ChunkResult out;
    if (chunk.probe >= 0) {  // B(p) at one probe, again and again
        const ProbePoint& at = probe_points[std::size_t(chunk.probe)];
        Rng rng(seed, kProbePathStream + std::uint64_t(chunk.probe), chunk.index);
        for (long n = 0; n < chunk.paths; ++n)
            out.estimate.add(tracer.radiosityAt(at.polygon, at.probe.position, rng, out.statistics));
        return out;
    }
    Rng rng(seed, chunk.surface, chunk.index);  // an area mean: points on a jittered 32 x 32 grid
    for (long n = 0; n < chunk.paths; ++n) {
        const double u1 = (double(n % kChunkGrid) + rng.uniform()) / kChunkGrid;
        const double u2 = (double(n / kChunkGrid % kChunkGrid) + rng.uniform()) / kChunkGrid;
        Vec3 x;
        const std::size_t polygon = tracer.pointOnSurface(chunk.surface, u1, u2, x);
        out.estimate.add(tracer.radiosityAt(polygon, x, rng, out.statistics));
    }
    return out;
}

}  // namespace

Reference computeReference(const Scene& scene, const PathTracerOptions& options, const RunContext& context) {
    checkOptions(options);
    const auto started = std::chrono::steady_clock::now();
    context.report("reference", 0.0);

    // The geometry: one element per input polygon (the `none` mesher), in an Embree scene.
    const StageChoice<Mesher> one_per_polygon = chooseKernel<Mesher>("none", "reference");
    const Mesh mesh = one_per_polygon.entry->create(one_per_polygon.params)->build(scene, context);
    const PathTracer tracer(mesh, context);
    const std::size_t surface_count = scene.surfaces.size();
    const std::size_t region_count = tracer.surfaces().size();  // surfaces, then faces

    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    const std::size_t batch_size = std::size_t(8 * std::max(1, arena.max_concurrency()));

    // Runs `chunks` in parallel, batch by batch (progress and cancel between batches), each
    // into its own slot: the results do not depend on which thread ran what.
    auto runChunks = [&](const std::vector<Chunk>& chunks, const std::vector<ProbePoint>& probe_points,
                         double progress_from, double progress_to) {
        std::vector<ChunkResult> results(chunks.size());
        for (std::size_t begin = 0; begin < chunks.size(); begin += batch_size) {
            context.throwIfCancelled();
            const std::size_t end = std::min(chunks.size(), begin + batch_size);
            arena.execute([&] {
                tbb::parallel_for(std::size_t(begin), end, [&](std::size_t k) {
                    const FlushDenormalsGuard denormals_flushed;
                    context.throwIfCancelled();
                    results[k] = traceChunk(tracer, chunks[k], probe_points, options.seed);
                });
            });
            const double done = double(end) / double(chunks.size());
            context.report("reference", progress_from + (progress_to - progress_from) * done);
        }
        return results;
    };

    PathStatistics statistics;
    long paths_total = 0;

    // ---- 1. Area means, in rounds --------------------------------------------------------
    std::vector<RunningMean> means(region_count);
    std::vector<long> chunks_done(region_count, 0);
    std::vector<bool> traced(region_count, false);  // needs paths: area > 0 and rho != 0
    for (std::size_t r = 0; r < region_count; ++r)
        traced[r] = tracer.surfaces()[r].area > 0.0 &&
                    maxChannel(scene.surfaces[tracer.surfaces()[r].surface].reflectance) > 0.0;
    const long min_chunks = chunksFor(options.min_paths_per_surface);
    const long max_chunks = std::max(min_chunks, options.max_paths_per_surface / kChunkPaths);
    int max_rounds = 1;
    for (long c = min_chunks; c < max_chunks; c *= 2) ++max_rounds;
    const double area_share = options.probes_per_surface > 0 ? 0.8 : 1.0;  // of the progress bar

    auto areaMean = [&](std::size_t s) -> Rgb {
        if (traced[s]) return means[s].mean;
        return tracer.surfaces()[s].area > 0.0 ? scene.surfaces[tracer.surfaces()[s].surface].emitted_radiosity
                                               : Rgb(0.0);  // B = E
    };
    auto needsMorePaths = [&](std::size_t s, double scene_max) {
        if (!traced[s] || chunks_done[s] >= max_chunks) return false;
        if (chunks_done[s] == 0) return true;
        const Rgb error = means[s].standardError();
        for (int c = 0; c < 3; ++c)
            if (means[s].mean[c] > 1e-12 * scene_max && error[c] > options.target_relative_error * means[s].mean[c])
                return true;  // SE / mean above the target in a channel that matters
        return false;
    };

    for (int round = 0;; ++round) {
        double scene_max = 0.0;
        for (std::size_t s = 0; s < region_count; ++s) scene_max = std::max(scene_max, maxChannel(areaMean(s)));
        std::vector<Chunk> chunks;
        std::vector<std::size_t> growing;
        for (std::size_t s = 0; s < region_count; ++s) {
            if (!needsMorePaths(s, scene_max)) continue;
            const long target = chunks_done[s] == 0 ? min_chunks : std::min(max_chunks, 2 * chunks_done[s]);
            for (long c = chunks_done[s]; c < target; ++c) chunks.push_back({s, -1, std::uint64_t(c), kChunkPaths});
            chunks_done[s] = target;
            growing.push_back(s);
        }
        if (chunks.empty()) break;
        const double from = area_share * double(round) / max_rounds, to = area_share * double(round + 1) / max_rounds;
        const std::vector<ChunkResult> results = runChunks(chunks, {}, from, to);
        for (std::size_t k = 0; k < chunks.size(); ++k) {  // in chunk order: surface, then chunk index
            means[chunks[k].surface].add(results[k].estimate);
            statistics.add(results[k].statistics);
            paths_total += chunks[k].paths;
        }
    }

    Reference reference;
    reference.scene_name = scene.name;
    reference.scene_hash = hashScene(scene);
    reference.method = kMethod;
    for (std::size_t s = 0; s < surface_count; ++s) {
        ReferenceSurface out;
        out.name = scene.surfaces[s].name;
        out.area = tracer.surfaces()[s].area;
        out.mean = areaMean(s);
        out.standard_error = traced[s] ? means[s].standardError() : Rgb(0.0);
        out.paths = traced[s] ? means[s].count : 0;
        reference.surfaces.push_back(out);
    }
    std::vector<long> region_of_face(tracer.faces().faces.size(), -1);
    for (std::size_t r = surface_count; r < region_count; ++r)
        region_of_face[std::size_t(tracer.surfaces()[r].face)] = long(r);
    for (std::size_t f = 0; f < tracer.faces().faces.size(); ++f) {
        const Face& face = tracer.faces().faces[f];
        const ReferenceSurface& whole = reference.surfaces[std::size_t(face.surface)];
        ReferenceFace out{face.name, face.surface, whole.area, whole.mean, whole.standard_error, 0};
        if (const long r = region_of_face[f]; r >= 0) {  // a face of its own: its own paths
            out.area = tracer.surfaces()[std::size_t(r)].area;
            out.mean = areaMean(std::size_t(r));
            out.standard_error = traced[std::size_t(r)] ? means[std::size_t(r)].standardError() : Rgb(0.0);
            out.paths = traced[std::size_t(r)] ? means[std::size_t(r)].count : 0;
        }
        reference.faces.push_back(out);
    }
    context.report("reference", area_share);

    // ---- 2. Probes -----------------------------------------------------------------------
    std::vector<ProbePoint> probe_points;
    const int per_surface = options.probes_per_surface;
    const int columns = int(std::ceil(std::sqrt(double(per_surface))));
    const int rows = columns > 0 ? (per_surface + columns - 1) / columns : 0;
    for (std::size_t s = 0; s < surface_count; ++s) {
        if (!(tracer.surfaces()[s].area > 0.0)) continue;
        Rng rng(options.probe_seed != 0 ? options.probe_seed : options.seed, kProbePlacementStream + s);
        for (int k = 0; k < per_surface; ++k) {  // jittered columns x rows grid over (u1, u2)
            const double u1 = (double(k % columns) + rng.uniform()) / columns;
            const double u2 = (double(k / columns) + rng.uniform()) / rows;
            ProbePoint point{};
            point.polygon = tracer.pointOnSurface(s, u1, u2, point.probe.position);
            point.probe.surface = int(s);
            point.probe.normal = tracer.polygon(point.polygon).normal;
            probe_points.push_back(point);
        }
    }
    std::vector<Chunk> probe_chunks;
    for (std::size_t p = 0; p < probe_points.size(); ++p) {
        if (!traced[std::size_t(probe_points[p].probe.surface)]) continue;  // rho = 0: B = E, no paths
        for (long c = 0; c * kChunkPaths < options.paths_per_probe; ++c)
            probe_chunks.push_back({std::size_t(probe_points[p].probe.surface), long(p), std::uint64_t(c),
                                    std::min(kChunkPaths, options.paths_per_probe - c * kChunkPaths)});
    }
    const std::vector<ChunkResult> probe_results = runChunks(probe_chunks, probe_points, area_share, 1.0);
    std::vector<RunningMean> probe_means(probe_points.size());
    for (std::size_t k = 0; k < probe_chunks.size(); ++k) {  // in chunk order: probe, then chunk index
        probe_means[std::size_t(probe_chunks[k].probe)].add(probe_results[k].estimate);
        statistics.add(probe_results[k].statistics);
        paths_total += probe_chunks[k].paths;
    }
    for (std::size_t p = 0; p < probe_points.size(); ++p) {
        ReferenceProbe probe = probe_points[p].probe;
        const std::size_t s = std::size_t(probe.surface);
        probe.radiosity = traced[s] ? probe_means[p].mean : scene.surfaces[s].emitted_radiosity;
        probe.standard_error = traced[s] ? probe_means[p].standardError() : Rgb(0.0);
        probe.paths = traced[s] ? probe_means[p].count : 0;
        reference.probes.push_back(probe);
    }

    for (const ReferenceSurface& s : reference.surfaces)
        for (int c = 0; c < 3; ++c)
            if (!std::isfinite(s.mean[c]) || !std::isfinite(s.standard_error[c]))
                throw NumericalError("reference: surface " + s.name + ": non-finite radiosity");
    for (const ReferenceFace& f : reference.faces)
        for (int c = 0; c < 3; ++c)
            if (!std::isfinite(f.mean[c]) || !std::isfinite(f.standard_error[c]))
                throw NumericalError("reference: face " + f.name + ": non-finite radiosity");
    for (const ReferenceProbe& p : reference.probes)
        for (int c = 0; c < 3; ++c)
            if (!std::isfinite(p.radiosity[c]) || !std::isfinite(p.standard_error[c]))
                throw NumericalError("reference: a probe of surface " +
                                     reference.surfaces[std::size_t(p.surface)].name + ": non-finite radiosity");

    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    reference.provenance = {
        {"method", kMethod},
        {"estimator", kEstimator},
        {"seed", options.seed},
        {"threads", options.threads},
        {"threads_note", "the result does not depend on the thread count"},
        {"paths_total", paths_total},
        {"paths_per_probe", options.paths_per_probe},
        {"probes_per_surface", options.probes_per_surface},
        {"min_paths_per_surface", options.min_paths_per_surface},
        {"max_paths_per_surface", options.max_paths_per_surface},
        {"chunk_paths", kChunkPaths},
        {"target_relative_error", options.target_relative_error},
        {"time_s", seconds},
        {"rays_total", statistics.rays},
        {"bounce_cap", tracer.bounceCap()},
        {"rays_escaped", statistics.escaped},
        {"rays_back_face", statistics.back_faces},
        {"paths_truncated", statistics.truncated},
    };
    context.report("reference", 1.0);
    return reference;
}

}  // namespace rad
