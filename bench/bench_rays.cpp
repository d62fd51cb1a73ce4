// Rays per second of the montecarlo form-factor kernel against raw Embree.
//
// On the Cornell box (scenes/cornell_box/cornell_box.json, meshed uniform:max_edge=0.05):
//   hemisphere: every row through the kernel (closest-hit rays), against the same rays
//               (same generator, same origins and directions) traced with bare
//               rtcIntersect1 / rtcIntersect1M / rtcIntersect16 on an identical Embree scene;
//   pairs:      every `stride`-th row through the kernel (shadow rays), against the same
//               shadow segments traced with bare rtcOccluded1 / rtcOccluded1M / rtcOccluded16.
// The raw rays are generated before the clock starts, so "raw" is Embree alone; the best of
// the raw variants is the baseline. Kernel and raw run on the same TBB arena (--threads N,
// default all cores), each timed as the best of --repeat runs. Prints kernel rays/s, raw
// rays/s, their ratio and PASS when the ratio is at least 0.7.
//
//   bench_rays [--threads N] [--samples S] [--pair-samples S] [--stride K] [--repeat R] [--scene PATH] [--kernel-only]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/driver.h"
#include "core/occlusion.h"
#include "core/random.h"
#include "formfactors/embree_scene.h"
#include "scene/scene_loader.h"

using namespace rad;

namespace {

struct Options {
    int threads = 0;
    std::uint64_t samples = 1024;      // hemisphere rays per element
    std::uint64_t pair_samples = 16;   // point pairs per element pair
    std::size_t stride = 8;            // pairs: every stride-th row
    int repeat = 3;
    bool kernel_only = false;  // --kernel-only: skip the raw Embree runs (for profiling)
    std::string scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
};

Options parse(int argc, char** argv) {
    Options o;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        auto next = [&]() -> std::string {
            if (k + 1 >= argc) {
                std::fprintf(stderr, "bench_rays: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++k];
        };
        if (a == "--threads") o.threads = std::stoi(next());
        else if (a == "--samples") o.samples = std::stoull(next());
        else if (a == "--pair-samples") o.pair_samples = std::stoull(next());
        else if (a == "--stride") o.stride = std::max<std::size_t>(1, std::stoull(next()));
        else if (a == "--repeat") o.repeat = std::max(1, std::stoi(next()));
        else if (a == "--scene") o.scene = next();
        else if (a == "--kernel-only") o.kernel_only = true;
        else {
            std::fprintf(stderr,
                         "usage: bench_rays [--threads N] [--samples S] [--pair-samples S] [--stride K] [--repeat R] "
                         "[--scene PATH]\n");
            std::exit(a == "--help" || a == "-h" ? 0 : 2);
        }
    }
    return o;
}

double seconds(const std::function<void()>& f) {
    const auto start = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The kernel's generator (montecarlo.cpp): 32 random bits as a uniform in [0, 1).
double uniform32(Rng& rng) { return double(rng.nextUint()) * 0x1.0p-32; }

void fillRay(RTCRay& ray, const std::array<float, 3>& o, float dx, float dy, float dz, float tfar) {
    ray.org_x = o[0];
    ray.org_y = o[1];
    ray.org_z = o[2];
    ray.tnear = 0.0f;
    ray.dir_x = dx;
    ray.dir_y = dy;
    ray.dir_z = dz;
    ray.time = 0.0f;
    ray.tfar = tfar;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
}

struct alignas(64) Valid16 {  // packet masks must be 64-byte aligned
    int v[16];
    int& operator[](std::size_t l) { return v[l]; }
    int* data() { return v; }
};

// Prepared rays, row by row, in the layouts of the three Embree APIs: closest-hit rays as
// RTCRayHit (single and stream APIs) and RTCRayHit16 packets, shadow rays as RTCRay and
// RTCRay16. Embree writes into them, so reset() restores tfar (and the hit) between passes,
// outside the clock.
struct RayRows {
    std::vector<std::vector<RTCRay>> rows;  // as generated
    std::vector<std::vector<RTCRayHit>> hits;
    std::vector<std::vector<RTCRayHit16>> hit_packets;
    std::vector<std::vector<RTCRay16>> ray_packets;
    std::vector<std::vector<Valid16>> valid;

    std::size_t count() const {
        std::size_t n = 0;
        for (const auto& r : rows) n += r.size();
        return n;
    }

    void layout(bool occlusion) {
        const std::size_t n = rows.size();
        hits.assign(n, {});
        hit_packets.assign(n, {});
        ray_packets.assign(n, {});
        valid.assign(n, {});
        for (std::size_t r = 0; r < n; ++r) {
            const auto& row = rows[r];
            const std::size_t packets = (row.size() + 15) / 16;
            valid[r].resize(packets);
            if (occlusion) ray_packets[r].resize(packets);
            else {
                hits[r].resize(row.size());
                for (std::size_t k = 0; k < row.size(); ++k) hits[r][k].ray = row[k];
                hit_packets[r].resize(packets);
            }
            for (std::size_t p = 0; p < packets; ++p)
                for (std::size_t l = 0; l < 16; ++l) {
                    const std::size_t k = p * 16 + l;
                    valid[r][p][l] = k < row.size() ? -1 : 0;
                    const RTCRay& s = row[std::min(k, row.size() - 1)];
                    auto fill = [&](auto& ray) {
                        ray.org_x[l] = s.org_x, ray.org_y[l] = s.org_y, ray.org_z[l] = s.org_z;
                        ray.dir_x[l] = s.dir_x, ray.dir_y[l] = s.dir_y, ray.dir_z[l] = s.dir_z;
                        ray.tnear[l] = 0.0f, ray.tfar[l] = s.tfar, ray.time[l] = 0.0f;
                        ray.mask[l] = 0xFFFFFFFFu, ray.id[l] = 0, ray.flags[l] = 0;
                    };
                    if (occlusion) fill(ray_packets[r][p]);
                    else fill(hit_packets[r][p].ray);
                }
        }
        reset();
    }

    void reset() {
        for (std::size_t r = 0; r < rows.size(); ++r) {
            for (std::size_t k = 0; k < hits[r].size(); ++k) {
                hits[r][k].ray.tfar = rows[r][k].tfar;
                hits[r][k].hit.geomID = RTC_INVALID_GEOMETRY_ID;
                hits[r][k].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            }
            for (std::size_t p = 0; p < hit_packets[r].size(); ++p)
                for (std::size_t l = 0; l < 16; ++l) {
                    hit_packets[r][p].ray.tfar[l] = rows[r][std::min(p * 16 + l, rows[r].size() - 1)].tfar;
                    hit_packets[r][p].hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
                    hit_packets[r][p].hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
                }
            for (std::size_t p = 0; p < ray_packets[r].size(); ++p)
                for (std::size_t l = 0; l < 16; ++l) ray_packets[r][p].tfar[l] = rows[r][std::min(p * 16 + l, rows[r].size() - 1)].tfar;
        }
    }
};

// Raw tracing of prepared rays, row by row in parallel, one of three Embree APIs. Shadow
// rays through the single and stream APIs work on `rows` itself (reset by the caller).
enum class Api { Single, Stream, Packet16 };
const char* apiName(Api api, bool occlusion) {
    switch (api) {
        case Api::Single: return occlusion ? "rtcOccluded1" : "rtcIntersect1";
        case Api::Stream: return occlusion ? "rtcOccluded1M" : "rtcIntersect1M";
        default: return occlusion ? "rtcOccluded16" : "rtcIntersect16";
    }
}

void traceRaw(const EmbreeScene& scene, RayRows& rays, std::vector<std::vector<RTCRay>>& shadow, Api api, bool occlusion,
              bool coherent) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.rows.size(), 1), [&](const auto& range) {
        const FlushDenormalsGuard guard;
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        for (std::size_t r = range.begin(); r != range.end(); ++r) {
            if (api == Api::Packet16) {
                for (std::size_t p = 0; p < rays.valid[r].size(); ++p) {
                    if (occlusion) rtcOccluded16(rays.valid[r][p].data(), scene.handle(), &ctx, &rays.ray_packets[r][p]);
                    else rtcIntersect16(rays.valid[r][p].data(), scene.handle(), &ctx, &rays.hit_packets[r][p]);
                }
            } else if (occlusion) {
                auto& work = shadow[r];
                if (api == Api::Single) {
                    for (RTCRay& ray : work) rtcOccluded1(scene.handle(), &ctx, &ray);
                } else {
                    for (std::size_t k = 0; k < work.size(); k += 64)
                        rtcOccluded1M(scene.handle(), &ctx, work.data() + k,
                                      unsigned(std::min<std::size_t>(64, work.size() - k)), sizeof(RTCRay));
                }
            } else {
                auto& hits = rays.hits[r];
                if (api == Api::Single) {
                    for (RTCRayHit& h : hits) rtcIntersect1(scene.handle(), &ctx, &h);
                } else {
                    for (std::size_t k = 0; k < hits.size(); k += 64)
                        rtcIntersect1M(scene.handle(), &ctx, hits.data() + k,
                                       unsigned(std::min<std::size_t>(64, hits.size() - k)), sizeof(RTCRayHit));
                }
            }
        }
    });
}

// The kernel's hemisphere rays, row by row (montecarlo.cpp, hemisphereRow).
RayRows hemisphereRays(const Mesh& mesh, const EmbreeScene& scene, std::uint64_t seed, std::uint64_t samples) {
    RayRows out;
    out.rows.resize(mesh.size());
    tbb::parallel_for(std::size_t(0), mesh.size(), [&](std::size_t i) {
        const Element& e = mesh.elements[i];
        const ElementSampler sampler(mesh.polygon(i));
        const Frame frame(e.normal);
        const Vec3 lift = e.normal * scene.offset();
        Rng rng(seed, i);
        auto& row = out.rows[i];
        row.resize(samples);
        for (std::uint64_t k = 0; k < samples; ++k) {
            const double u1 = uniform32(rng), u2 = uniform32(rng);
            const Vec3 x = sampler.sample(u1, u2) + lift;
            const Vec3 d = cosineDirectionByRejection(frame, [&] { return uniform32(rng); });
            fillRay(row[k], scene.toLocal(x), float(d.x), float(d.y), float(d.z), std::numeric_limits<float>::infinity());
        }
    });
    return out;
}

bool anyInFront(const std::vector<Vec3>& polygon, const Vec3& point, const Vec3& normal) {
    for (const Vec3& v : polygon)
        if (glm::dot(normal, v - point) > 0.0) return true;
    return false;
}

// The kernel's shadow rays for the rows it computes (montecarlo.cpp, pairsRow).
RayRows pairRays(const Mesh& mesh, const EmbreeScene& scene, std::uint64_t seed, std::uint64_t samples,
                 const std::vector<std::size_t>& rows) {
    const OcclusionAnalysis occlusion(mesh);  // the rows these rows read, as the kernel does
    std::vector<ElementSampler> samplers;
    std::vector<std::vector<Vec3>> polygons;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        polygons.push_back(mesh.polygon(i));
        samplers.emplace_back(polygons.back());
    }
    RayRows out;
    out.rows.resize(rows.size());
    tbb::parallel_for(std::size_t(0), rows.size(), [&](std::size_t r) {
        const std::size_t i = rows[r];
        const Element& a = mesh.elements[i];
        for (std::size_t j = 0; j < mesh.size(); ++j) {
            const Element& b = mesh.elements[j];
            if (j == i || !anyInFront(polygons[j], polygons[i].front(), a.normal) ||
                !anyInFront(polygons[i], polygons[j].front(), b.normal))
                continue;
            if (!occlusion.mayBeBlocked(a.polygon, b.polygon)) continue;
            Rng rng(seed, i, j);
            for (std::uint64_t k = 0; k < samples; ++k) {
                const double u1 = uniform32(rng), u2 = uniform32(rng), u3 = uniform32(rng), u4 = uniform32(rng);
                const Vec3 x = samplers[i].sample(u1, u2), y = samplers[j].sample(u3, u4);
                if (pointPairKernel(x, a.normal, y, b.normal) == 0.0) continue;
                const Vec3 from = x + (a.normal * scene.offset() - scene.centre());
                const Vec3 to = y + (b.normal * scene.offset() - scene.centre());
                RTCRay ray;
                fillRay(ray, {float(from.x), float(from.y), float(from.z)}, float(to.x - from.x), float(to.y - from.y),
                        float(to.z - from.z), 1.0f);
                out.rows[r].push_back(ray);
            }
        }
    });
    return out;
}

struct Result {
    double kernel_rate = 0, raw_rate = 0;
    std::string raw_api;
};

void printResult(const char* name, const Result& r) {
    const double ratio = r.kernel_rate / r.raw_rate;
    std::printf("%-11s %14.3e %14.3e  %-26s %6.3f   >= 0.7   %s\n", name, r.kernel_rate, r.raw_rate, r.raw_api.c_str(), ratio,
                ratio >= 0.7 ? "PASS" : "FAIL");
}

}  // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const Options options = parse(argc, argv);
    try {
        DriverOptions driver_options;
        driver_options.threads = options.threads;
        Driver driver(std::make_shared<Scene>(loadScene(options.scene)), driver_options, RunContext{});
        driver.setMesher(chooseKernel<Mesher>("uniform:max_edge=0.05", "bench"));
        driver.setFormFactors(chooseKernel<FormFactorKernel>("montecarlo", "bench"));
        driver.setSolver(chooseKernel<Solver>("direct", "bench"));
        const Mesh& mesh = driver.mesh();
        tbb::task_arena arena = options.threads > 0 ? tbb::task_arena(options.threads) : tbb::task_arena();
        const std::uint64_t seed = 1;
        RunContext context;
        context.seed = seed;
        const EmbreeScene raw_scene(mesh);
        std::printf("bench_rays: %s, %zu elements (%zu Embree quads), %d threads, best of %d\n", options.scene.c_str(),
                    mesh.size(), raw_scene.primitiveCount(), arena.max_concurrency(), options.repeat);

        auto makeKernel = [&](const std::string& spec) {
            const auto choice = chooseKernel<FormFactorKernel>(spec, "bench");
            std::unique_ptr<FormFactorKernel> kernel = choice.entry->create(choice.params);
            arena.execute([&] { kernel->prepare(mesh, context); });
            return kernel;
        };
        // Rows through the kernel, in parallel as FormFactorMatrix::computeAll does.
        auto runKernel = [&](const FormFactorKernel& kernel, const std::vector<std::size_t>& rows) {
            arena.execute([&] {
                tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows.size(), 1), [&](const auto& range) {
                    std::vector<double> row(mesh.size());
                    for (std::size_t r = range.begin(); r != range.end(); ++r) {
                        std::fill(row.begin(), row.end(), 0.0);
                        kernel.computeRow(rows[r], row, context);
                    }
                });
            });
        };
        // One strategy: kernel and every raw variant (API x coherence flag) in turn, `repeat`
        // rounds, interleaved so that the machine's load drifts into all of them alike; the
        // best time of each counts.
        auto measure = [&](const FormFactorKernel& kernel, const std::vector<std::size_t>& rows, RayRows& rays,
                           bool occlusion, const char* counter, Result& result) {
            if (!options.kernel_only) arena.execute([&] { rays.layout(occlusion); });
            const double before = kernel.statistics()[counter].get<double>();
            double kernel_time = std::numeric_limits<double>::infinity();
            std::vector<double> raw_time(6, std::numeric_limits<double>::infinity());
            std::vector<std::vector<RTCRay>> shadow;
            for (int round = 0; round < options.repeat; ++round) {
                kernel_time = std::min(kernel_time, seconds([&] { runKernel(kernel, rows); }));
                if (options.kernel_only) continue;
                for (int v = 0; v < 6; ++v) {
                    rays.reset();
                    if (occlusion) shadow = rays.rows;
                    const Api api = Api(v / 2);
                    const bool coherent = v % 2 == 1;
                    raw_time[std::size_t(v)] = std::min(raw_time[std::size_t(v)], seconds([&] {
                        arena.execute([&] { traceRaw(raw_scene, rays, shadow, api, occlusion, coherent); });
                    }));
                }
            }
            const double traced = (kernel.statistics()[counter].get<double>() - before) / options.repeat;
            result.kernel_rate = traced / kernel_time;
            std::printf("  kernel                          %12.3e rays/s\n", result.kernel_rate);
            if (!options.kernel_only && double(rays.count()) != traced)
                std::printf("  WARNING: %zu raw rays, the kernel traced %.0f\n", rays.count(), traced);
            if (options.kernel_only) result.raw_rate = 1.0;
            for (int v = 0; v < 6 && !options.kernel_only; ++v) {
                const double rate = double(rays.count()) / raw_time[std::size_t(v)];
                const std::string name = std::string(apiName(Api(v / 2), occlusion)) + (v % 2 ? " coherent" : " incoherent");
                std::printf("  raw %-27s %12.3e rays/s\n", name.c_str(), rate);
                if (rate > result.raw_rate) {
                    result.raw_rate = rate;
                    result.raw_api = name;
                }
            }
            return kernel_time;
        };

        std::vector<std::size_t> all(mesh.size());
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
        std::vector<std::size_t> some;
        for (std::size_t i = 0; i < mesh.size(); i += options.stride) some.push_back(i);

        // ---- hemisphere -----------------------------------------------------------------
        Result hemisphere;
        {
            auto kernel = makeKernel("montecarlo:strategy=hemisphere,samples=" + std::to_string(options.samples));
            RayRows rays;
            if (!options.kernel_only) arena.execute([&] { rays = hemisphereRays(mesh, raw_scene, seed, options.samples); });
            std::printf("hemisphere: %zu rows x %llu rays (closest hit)\n", all.size(), (unsigned long long)options.samples);
            measure(*kernel, all, rays, false, "hemisphere_rays", hemisphere);
            const auto stats = kernel->statistics();
            std::printf("  back-face fraction %.4f, escaped fraction %.4f (the Cornell box is open at the front)\n",
                        stats["back_face_fraction"].get<double>(), stats["escaped_fraction"].get<double>());
        }

        // ---- pairs ----------------------------------------------------------------------
        Result pairs;
        {
            auto kernel = makeKernel("montecarlo:strategy=pairs,samples=" + std::to_string(options.pair_samples));
            RayRows rays;
            if (!options.kernel_only)
                arena.execute([&] { rays = pairRays(mesh, raw_scene, seed, options.pair_samples, some); });
            std::printf("pairs: %zu rows (every %zu-th) x %zu columns x %llu point pairs (shadow rays)\n", some.size(),
                        options.stride, mesh.size(), (unsigned long long)options.pair_samples);
            const double t = measure(*kernel, some, rays, true, "shadow_rays", pairs);
            const auto stats = kernel->statistics();
            const double point_pairs = stats["point_pairs"].get<double>() / options.repeat;
            std::printf("  %.3e point pairs/s; %.0f%% of point pairs needed a ray, %.1f%% of shadow rays blocked\n",
                        point_pairs / t, 100.0 * stats["shadow_rays"].get<double>() / stats["point_pairs"].get<double>(),
                        100.0 * stats["blocked_fraction"].get<double>());
        }

        std::printf("\n%-11s %14s %14s  %-26s %6s   %-7s  %s\n", "strategy", "kernel rays/s", "raw rays/s", "(raw api)", "ratio",
                    "target", "result");
        printResult("hemisphere", hemisphere);
        printResult("pairs", pairs);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_rays: %s\n", e.what());
        return 1;
    }
    return 0;
}
