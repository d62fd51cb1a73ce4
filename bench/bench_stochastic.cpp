// The stochastic solvers on the Cornell box (scenes/cornell_box/cornell_box.json):
//
// 1. Rays per second of one batch of the solvers' ray shooting (solvers/ray_shooting.h: source
//    picked by power, uniform point, cosine direction, rtcIntersect16, the hit summed in ray
//    order), against raw Embree in the same run: the same kind of rays (power-sampled origins,
//    cosine directions) generated before the clock starts and traced with bare rtcIntersect16
//    on the same scene, in parallel over the same TBB arena, the two interleaved (best of 2 x
//    --repeats each; the machines are shared). Mesh uniform:max_edge=0.05. Target:
//    a ratio of at least 0.7.
// 2. The whole `radiosity solve` process with stochastic_jacobi (fork, exec, wait: outputs
//    included, median of --repeats), its worst and area-weighted mean surface error against the
//    path-traced reference (run.json's error block). Targets (issue 11): worst <= 3%, mean
//    <= 0.5%, in <= 0.5 s. The mesh is max_edge 0.025: at 0.05 the mesh's own error (constant
//    elements, the converged Galerkin solution) is 0.69% mean, above the target whatever the rays.
// 3. 50,000 elements (uniform:max_edge=0.0075: 51,522), the whole process once: no form factor
//    is stored, so memory grows as N. Target (issue 11): within 60 s and 2 GB. Its errors are
//    printed.
//
//   bench_stochastic [--threads N] [--rays R] [--repeats K] [--max-edge H] [--solver SPEC] [--skip-50k]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "bench_process.h"
#include "core/driver.h"
#include "core/random.h"
#include "formfactors/embree_scene.h"
#include "scene/scene_loader.h"
#include "solvers/ray_shooting.h"

using namespace rad;
namespace fs = std::filesystem;

namespace {

struct Options {
    int threads = 0;
    std::uint64_t rays = std::uint64_t(1) << 21;
    int repeats = 3;
    double max_edge = 0.025;
    std::string solver = "stochastic_jacobi:tolerance=0.04";  // 50,000 rays an iteration, to an error estimate of 0.04
    std::string scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
    bool skip_large = false;
};

double seconds(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Raw Embree's rays: packets made beforehand, the same kind as the solvers' (power-sampled
// sources, uniform points, cosine directions).
std::vector<RTCRay16> makeRays(const Mesh& mesh, const EmbreeScene& scene, const std::vector<Rgb>& power,
                               std::uint64_t rays) {
    const std::size_t packets = std::size_t((rays + 15) / 16);
    std::vector<RTCRay16> made(packets);
    std::vector<double> cumulative;
    double total = 0.0;
    for (const Rgb& p : power) cumulative.push_back(total += p.r + p.g + p.b);
    std::vector<ElementSampler> samplers;
    std::vector<Frame> frames;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        samplers.emplace_back(mesh.polygon(i));
        frames.emplace_back(mesh.elements[i].normal);
    }
    Rng rng(7, 1);
    for (std::size_t p = 0; p < packets; ++p) {
        RTCRay16& r = made[p];
        for (int k = 0; k < 16; ++k) {
            const double u = rng.uniform() * total;
            const std::size_t i = std::min<std::size_t>(
                std::size_t(std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin()), mesh.size() - 1);
            const auto o = scene.toLocal(samplers[i].sample(rng.uniform(), rng.uniform()) +
                                         mesh.elements[i].normal * scene.offset());
            const Vec3 d = cosineDirectionByRejection(frames[i], [&] { return rng.uniform(); });
            r.org_x[k] = o[0], r.org_y[k] = o[1], r.org_z[k] = o[2];
            r.dir_x[k] = float(d.x), r.dir_y[k] = float(d.y), r.dir_z[k] = float(d.z);
            r.tnear[k] = 0.0f, r.tfar[k] = std::numeric_limits<float>::infinity(), r.time[k] = 0.0f;
            r.mask[k] = 0xFFFFFFFFu, r.id[k] = 0, r.flags[k] = 0;
        }
    }
    return made;
}

// Raw Embree: the packets traced in parallel with bare rtcIntersect16; rays/s.
double rawRate(const EmbreeScene& scene, const std::vector<RTCRay16>& made, tbb::task_arena& arena) {
    const std::size_t packets = made.size();
    std::vector<unsigned> hit_prim(packets * 16);
    {
        const auto start = std::chrono::steady_clock::now();
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, packets, 16), [&](const auto& range) {
                const FlushDenormalsGuard guard;
                RTCIntersectContext ctx;
                rtcInitIntersectContext(&ctx);
                alignas(64) RTCRayHit16 packet;
                alignas(64) int valid[16];
                std::fill(valid, valid + 16, -1);
                for (std::size_t p = range.begin(); p != range.end(); ++p) {
                    packet.ray = made[p];
                    for (int k = 0; k < 16; ++k) packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                    rtcIntersect16(valid, scene.handle(), &ctx, &packet);
                    for (int k = 0; k < 16; ++k) hit_prim[p * 16 + std::size_t(k)] = packet.hit.primID[k];
                }
            });
        });
        return double(packets * 16) / seconds(start);
    }
}

using bench::Process;

Process runSolve(const fs::path& radiosity, const Options& o, const fs::path& work) {
    char edge[64];
    std::snprintf(edge, sizeof edge, "uniform:max_edge=%g", o.max_edge);
    std::vector<std::string> args = {o.scene, "--mesher", edge, "--solver", o.solver};
    if (o.threads > 0) args.insert(args.end(), {"--threads", std::to_string(o.threads)});
    return bench::runSolve(radiosity, args, work);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--skip-50k") {
            o.skip_large = true;
            continue;
        }
        if (k + 1 >= argc) {
            std::fprintf(stderr, "bench_stochastic: %s needs a value\n", a.c_str());
            return 2;
        }
        const char* v = argv[++k];
        if (a == "--threads") o.threads = std::atoi(v);
        else if (a == "--rays") o.rays = std::strtoull(v, nullptr, 10);
        else if (a == "--repeats") o.repeats = std::max(1, std::atoi(v));
        else if (a == "--max-edge") o.max_edge = std::atof(v);
        else if (a == "--solver") o.solver = v;
        else {
            std::fprintf(stderr, "bench_stochastic: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    bool pass = true;
    try {
        // 1. Rays per second: the solvers' batch against raw Embree.
        const Scene scene = loadScene(o.scene);
        auto driver = std::make_unique<Driver>(std::make_shared<Scene>(scene), DriverOptions{}, RunContext{});
        driver->setMesher(chooseKernel<Mesher>("uniform:max_edge=0.05", "bench"));
        const Mesh& mesh = driver->mesh();
        const EmbreeScene& rays = driver->services().rays();
        // The power of a solution-like B: the emitters plus a uniform floor over every element.
        std::vector<Rgb> power;
        for (const Element& e : mesh.elements) power.push_back((e.emission + Rgb(1.0)) * e.area);
        tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
        const RayShooter shooter(mesh, rays);
        RunContext context;
        RayBatch batch;
        const std::vector<RTCRay16> made = makeRays(mesh, rays, power, o.rays);
        // Interleaved, best of 2 x repeats each: the machine's load changes between runs.
        double shot = 0.0, raw = 0.0;
        for (int rep = 0; rep < 2 * o.repeats; ++rep) {
            const auto start = std::chrono::steady_clock::now();
            arena.execute([&] { shooter.shoot(power, o.rays, 1, std::uint64_t(rep), context, batch); });
            shot = std::max(shot, double(o.rays) / seconds(start));
            raw = std::max(raw, rawRate(rays, made, arena));
        }
        const double ratio = shot / raw;
        std::printf("rays (%zu elements, %llu rays, %d threads): solvers' batch %.2f Mrays/s, raw rtcIntersect16 "
                    "%.2f Mrays/s, ratio %.2f (target >= 0.7) %s\n",
                    mesh.size(), (unsigned long long)o.rays, arena.max_concurrency(), shot / 1e6, raw / 1e6, ratio,
                    ratio >= 0.7 ? "PASS" : "FAIL");
        pass &= ratio >= 0.7;

        // 2. The whole process.
        const auto found = bench::radiosityBeside(argv[0]);
        if (!found) {
            std::fprintf(stderr, "bench_stochastic: radiosity: not found beside this program (build the `radiosity` target too)\n");
            return 1;
        }
        const fs::path radiosity = *found;
        const fs::path work = fs::temp_directory_path() / ("bench_stochastic." + std::to_string(getpid()));
        fs::create_directories(work);
        std::vector<Process> runs;
        for (int rep = 0; rep < o.repeats; ++rep) {
            runs.push_back(runSolve(radiosity, o, work));
            if (!runs.back().ok) {
                std::fprintf(stderr, "bench_stochastic: radiosity solve failed: %s\n", runs.back().failure.c_str());
                fs::remove_all(work);
                return 1;
            }
        }
        fs::remove_all(work);
        std::sort(runs.begin(), runs.end(), [](const Process& a, const Process& b) { return a.wall < b.wall; });
        const Process& median = runs[runs.size() / 2];
        const nlohmann::json& e = median.report.value("error", nlohmann::json::object());
        const double worst = e.value("surface_max", NAN), mean = e.value("surface_mean", NAN);
        const bool ok = median.wall <= 0.5 && worst <= 0.03 && mean <= 0.005;
        std::printf("radiosity solve --mesher uniform:max_edge=%g --solver %s: %ld elements, %.3f s whole process "
                    "(median of %d; solve %.3f s), worst surface %.2f%% (%s), mean %.3f%% (targets <= 0.5 s, 3%%, "
                    "0.5%%) %s\n",
                    o.max_edge, o.solver.c_str(), median.report.value("elements", 0L), median.wall, o.repeats,
                    median.report["times_s"].value("solve", NAN), 100 * worst,
                    e.value("worst_surface", std::string("?")).c_str(), 100 * mean, ok ? "PASS" : "FAIL");
        std::printf("peer: rpkCpp stochastic Jacobi (hierarchical), 100 rays/unit: 0.18 s, worst 8.8%%, mean 0.91%%; "
                    "random walk, 4k elements: 9.3 s, worst 2.1%%, mean 0.25%%\n");
        pass &= ok;

        // 3. 50k elements, once.
        if (!o.skip_large) {
            Options large = o;
            large.max_edge = 0.0075;
            fs::create_directories(work);
            const Process run = runSolve(radiosity, large, work);
            fs::remove_all(work);
            if (!run.ok) {
                std::fprintf(stderr, "bench_stochastic: the 50k-element run failed: %s\n", run.failure.c_str());
                return 1;
            }
            const long elements = run.report.value("elements", 0L);
            const double bytes = std::max(run.peak, run.report.value("peak_memory_bytes", 0.0));  // from outside, and its own
            const nlohmann::json& le = run.report.value("error", nlohmann::json::object());
            const bool large_ok = elements >= 50000 && run.wall <= 60.0 && bytes <= 2e9;
            std::printf("50k elements: --mesher uniform:max_edge=%g --solver %s: %ld elements, %.1f s whole process "
                        "(target <= 60 s), peak %.0f MB (target <= 2 GB), worst surface %.2f%%, mean %.3f%% %s\n",
                        large.max_edge, o.solver.c_str(), elements, run.wall, bytes / 1e6,
                        100 * le.value("surface_max", NAN), 100 * le.value("surface_mean", NAN),
                        large_ok ? "PASS" : "FAIL");
            pass &= large_ok;
        }
    } catch (const std::exception& ex) {
        std::fprintf(stderr, "bench_stochastic: %s\n", ex.what());
        return 1;
    }
    std::printf("%s\n", pass ? "PASS" : "FAIL");
    return pass ? 0 : 1;
}
