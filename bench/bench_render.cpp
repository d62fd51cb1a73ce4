// Rays per second of `radiosity render`'s final gathering against raw Embree.
//
// The Cornell box (scenes/cornell_box/cornell_box.json) is solved coarse (`radiosity solve
// --mesher uniform:max_edge=0.2`, hemicube, southwell), then rendered at 640x480 with
// `radiosity render --display final_gather` (64 hemisphere rays and 16 shadow rays per pixel,
// plus the camera ray), each a separate process; the render reports its own time (the image
// alone: not loading, meshing or writing) and the rays it traced. The baseline, in this
// process on the same mesh and thread count: the same kinds of rays with Embree alone, made
// before the clock starts: at points uniform by area on the mesh, 64 cosine-weighted
// closest-hit rays and 16 shadow rays to points on the light, per point, traced with bare
// rtcIntersect1 / rtcOccluded1 and with 16-ray packets (rtcIntersect16 / rtcOccluded16); the
// faster is the baseline. The render and the raw runs alternate, --repeat times, and the best
// of each counts (a slow spell of the shared machine then hits both alike). Prints both rates,
// the ratio and PASS when it is at least 0.6.
//
//   bench_render [--threads N] [--repeat R] [--size WxH] [--display SPEC] [--mesher SPEC]
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "bench_process.h"
#include "core/driver.h"
#include "core/random.h"
#include "formfactors/embree_scene.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;
using namespace rad;

namespace {

struct Options {
    int threads = 0;
    int repeat = 3;
    std::string size = "640x480";
    std::string display = "final_gather";
    std::string mesher = "uniform:max_edge=0.2";
    std::string scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
    std::size_t hemisphere = 64, shadow = 16;  // per point, as final_gather's defaults
};

Options parse(int argc, char** argv) {
    Options o;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        auto next = [&]() -> std::string {
            if (k + 1 >= argc) {
                std::fprintf(stderr, "bench_render: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++k];
        };
        if (a == "--threads") o.threads = std::stoi(next());
        else if (a == "--repeat") o.repeat = std::max(1, std::stoi(next()));
        else if (a == "--size") o.size = next();
        else if (a == "--display") o.display = next();
        else if (a == "--mesher") o.mesher = next();
        else {
            std::fprintf(stderr, "usage: bench_render [--threads N] [--repeat R] [--size WxH] [--display SPEC] [--mesher SPEC]\n");
            std::exit(a == "--help" || a == "-h" ? 0 : 2);
        }
    }
    return o;
}

struct Run {
    int status = -1;
    std::string output;
};

Run shell(const std::string& command) {
    const fs::path log = fs::temp_directory_path() / ("bench_render_" + std::to_string(::getpid()) + ".log");
    const int raw = std::system((command + " >" + log.string() + " 2>&1").c_str());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove(log);
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

// 16 rays from one origin: closest-hit (hemisphere) or shadow (to the light, tfar = 1).
struct RawPacket {
    std::array<float, 3> origin;
    float dx[16], dy[16], dz[16], tfar[16];
    bool shadow;
};

std::vector<RawPacket> makeRays(const Mesh& mesh, const EmbreeScene& scene, std::size_t points, const Options& o) {
    std::vector<double> cdf;  // by area
    std::vector<std::size_t> lights;
    double total = 0.0;
    for (const Element& e : mesh.elements) cdf.push_back(total += e.area);
    for (std::size_t i = 0; i < mesh.size(); ++i)
        if (mesh.elements[i].emission != Rgb(0.0)) lights.push_back(i);
    std::vector<ElementSampler> samplers;
    for (std::size_t i = 0; i < mesh.size(); ++i) samplers.emplace_back(mesh.polygon(i));
    const std::size_t per_point = (o.hemisphere + 15) / 16 + (o.shadow + 15) / 16;
    std::vector<RawPacket> packets(points * per_point);
    tbb::parallel_for(std::size_t(0), points, [&](std::size_t p) {
        Rng rng(99, p);
        const std::size_t i = std::size_t(std::lower_bound(cdf.begin(), cdf.end(), rng.uniform() * total) - cdf.begin());
        const Element& e = mesh.elements[std::min(i, mesh.size() - 1)];
        const Vec3 x = samplers[std::min(i, mesh.size() - 1)].sample(rng.uniform(), rng.uniform()) + e.normal * scene.offset();
        const Frame frame(e.normal);
        std::size_t k = p * per_point;
        for (std::size_t done = 0; done < o.hemisphere; done += 16, ++k) {
            RawPacket& packet = packets[k];
            packet.origin = scene.toLocal(x);
            packet.shadow = false;
            for (int l = 0; l < 16; ++l) {
                const Vec3 d = cosineDirectionByRejection(frame, [&] { return rng.uniform(); });
                packet.dx[l] = float(d.x), packet.dy[l] = float(d.y), packet.dz[l] = float(d.z);
                packet.tfar[l] = done + std::size_t(l) < o.hemisphere ? std::numeric_limits<float>::infinity() : -1.0f;
            }
        }
        for (std::size_t done = 0; done < o.shadow; done += 16, ++k) {
            RawPacket& packet = packets[k];
            packet.origin = scene.toLocal(x);
            packet.shadow = true;
            for (int l = 0; l < 16; ++l) {
                const std::size_t j = lights[std::size_t(rng.uniform() * double(lights.size())) % lights.size()];
                const auto y = scene.toLocal(samplers[j].sample(rng.uniform(), rng.uniform()) +
                                             mesh.elements[j].normal * scene.offset());
                packet.dx[l] = y[0] - packet.origin[0], packet.dy[l] = y[1] - packet.origin[1], packet.dz[l] = y[2] - packet.origin[2];
                packet.tfar[l] = done + std::size_t(l) < o.shadow ? 1.0f : -1.0f;  // tfar < 0: an unused lane
            }
        }
    });
    return packets;
}

// Traces every packet with the single-ray API or 16-wide packets; returns the rays traced and
// a checksum of what they hit (so that nothing can be optimised away).
std::pair<std::size_t, std::size_t> traceRaw(const EmbreeScene& scene, const std::vector<RawPacket>& packets, bool wide) {
    std::atomic<std::size_t> rays{0}, hits{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, packets.size(), 64), [&](const auto& range) {
        const FlushDenormalsGuard guard;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        std::size_t traced = 0, hit = 0;
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
            const RawPacket& p = packets[k];
            if (wide) {
                alignas(64) int valid[16];
                alignas(64) RTCRayHit16 query;
                for (int l = 0; l < 16; ++l) {
                    valid[l] = p.tfar[l] >= 0.0f ? -1 : 0;
                    RTCRay16& r = query.ray;
                    r.org_x[l] = p.origin[0], r.org_y[l] = p.origin[1], r.org_z[l] = p.origin[2];
                    r.dir_x[l] = p.dx[l], r.dir_y[l] = p.dy[l], r.dir_z[l] = p.dz[l];
                    r.tnear[l] = 0.0f, r.tfar[l] = p.tfar[l], r.time[l] = 0.0f;
                    r.mask[l] = 0xFFFFFFFFu, r.id[l] = 0, r.flags[l] = 0;
                    query.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
                    query.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
                    traced += valid[l] != 0;
                }
                if (p.shadow) {
                    rtcOccluded16(valid, scene.handle(), &context, &query.ray);
                    for (int l = 0; l < 16; ++l) hit += valid[l] && query.ray.tfar[l] < 0.0f;
                } else {
                    rtcIntersect16(valid, scene.handle(), &context, &query);
                    for (int l = 0; l < 16; ++l) hit += valid[l] && query.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID;
                }
                continue;
            }
            for (int l = 0; l < 16; ++l) {
                if (p.tfar[l] < 0.0f) continue;
                ++traced;
                RTCRayHit query;
                query.ray.org_x = p.origin[0], query.ray.org_y = p.origin[1], query.ray.org_z = p.origin[2];
                query.ray.dir_x = p.dx[l], query.ray.dir_y = p.dy[l], query.ray.dir_z = p.dz[l];
                query.ray.tnear = 0.0f, query.ray.tfar = p.tfar[l], query.ray.time = 0.0f;
                query.ray.mask = 0xFFFFFFFFu, query.ray.id = 0, query.ray.flags = 0;
                query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                if (p.shadow) {
                    rtcOccluded1(scene.handle(), &context, &query.ray);
                    hit += query.ray.tfar < 0.0f;
                } else {
                    rtcIntersect1(scene.handle(), &context, &query);
                    hit += query.hit.geomID != RTC_INVALID_GEOMETRY_ID;
                }
            }
        }
        rays += traced;
        hits += hit;
    });
    return {rays.load(), hits.load()};
}

double seconds(const std::chrono::steady_clock::time_point& start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
    const Options options = parse(argc, argv);
    const auto found = bench::radiosityBeside(argv[0]);
    if (!found) {
        std::fprintf(stderr, "bench_render: no radiosity beside this benchmark (build the `radiosity` target)\n");
        return 2;
    }
    const fs::path radiosity = *found;
    const fs::path work = fs::temp_directory_path() / ("bench_render_" + std::to_string(::getpid()));
    fs::create_directories(work);
    const std::string threads = options.threads > 0 ? " --threads " + std::to_string(options.threads) : "";
    const Run solved = shell(radiosity.string() + " solve " + options.scene + " --mesher " + options.mesher +
                             " --out " + (work / "solved").string() + " --quiet" + threads);
    if (solved.status != 0) {
        std::fprintf(stderr, "bench_render: the solve failed:\n%s", solved.output.c_str());
        fs::remove_all(work);
        return 1;
    }

    // The raw rays, made once before any clock starts, on the mesh the render rebuilds.
    const Scene scene = loadScene(options.scene);
    Driver driver(std::make_shared<Scene>(scene), {}, {});
    driver.setMesher(chooseKernel<Mesher>(options.mesher, "--mesher"));
    const Mesh& mesh = driver.mesh();
    tbb::task_arena arena = options.threads > 0 ? tbb::task_arena(options.threads) : tbb::task_arena();
    const EmbreeScene embree(mesh);
    int width = 640, height = 480;
    std::sscanf(options.size.c_str(), "%dx%d", &width, &height);
    std::vector<RawPacket> packets;
    arena.execute([&] { packets = makeRays(mesh, embree, std::max(1000, width * height / 4), options); });

    // Interleaved, best of --repeat each (the machine is shared: a slow spell hits both alike):
    // `radiosity render` (its own figures "in T s: N rays"), then raw Embree, single and 16-wide.
    double render_rate = 0.0, render_s = 0.0;
    unsigned long long render_rays = 0;
    double raw_best[2] = {0.0, 0.0};
    std::size_t raw_rays = 0;
    for (int r = 0; r < options.repeat; ++r) {
        const Run run = shell(radiosity.string() + " render " + (work / "solved").string() + " --display " +
                              options.display + " --size " + options.size + " --out " + (work / "render.png").string() +
                              threads);
        const std::size_t at = run.output.find(" in ");
        double s = 0.0;
        unsigned long long rays = 0;
        if (run.status != 0 || at == std::string::npos ||
            std::sscanf(run.output.c_str() + at, " in %lf s: %llu rays", &s, &rays) != 2 || !(s > 0.0)) {
            std::fprintf(stderr, "bench_render: the render failed or printed no figures:\n%s", run.output.c_str());
            fs::remove_all(work);
            return 1;
        }
        if (r == 0) std::printf("%s", run.output.substr(run.output.rfind("rendered")).c_str());
        if (double(rays) / s > render_rate) render_rate = double(rays) / s, render_s = s, render_rays = rays;
        for (int wide = 0; wide < 2; ++wide)
            arena.execute([&] {
                const auto start = std::chrono::steady_clock::now();
                const auto [traced, hits] = traceRaw(embree, packets, wide == 1);
                const double raw_s = seconds(start);
                (void)hits;
                raw_rays = traced;
                raw_best[wide] = std::max(raw_best[wide], double(traced) / raw_s);
            });
    }
    const char* names[2] = {"rtcIntersect1 / rtcOccluded1", "rtcIntersect16 / rtcOccluded16"};
    for (int wide = 0; wide < 2; ++wide)
        std::printf("  raw %-32s %12.3e rays/s (%zu rays)\n", names[wide], raw_best[wide], raw_rays);
    const int best = raw_best[1] > raw_best[0] ? 1 : 0;
    const double raw_rate = raw_best[best];
    const std::string raw_api = names[best];
    std::printf("bench_render: %s, %zu elements, %d threads, best of %d\n", options.scene.c_str(), mesh.size(),
                arena.max_concurrency(), options.repeat);
    fs::remove_all(work);

    const double ratio = render_rate / raw_rate;
    std::printf("\n%-34s %14s %14s  %-32s %6s   %-7s\n", "render", "rays/s", "raw rays/s", "(raw api)", "ratio", "target");
    std::printf("%-34s %14.3e %14.3e  %-32s %6.3f   >= 0.6   %s\n", (options.display + " " + options.size).c_str(),
                render_rate, raw_rate, raw_api.c_str(), ratio, ratio >= 0.6 ? "PASS" : "FAIL");
    std::printf("(render: %llu rays in %.3f s)\n", render_rays, render_s);
    return ratio >= 0.6 ? 0 : 1;
}
