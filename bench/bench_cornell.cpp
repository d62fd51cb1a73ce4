// bench_cornell: the Cornell box with both blocks, meshed uniformly into about 4096
// elements, form factors + Southwell to a residual of 1e-4 through rad::Driver, for the
// occluding form-factor kernels (issue 3's target: hemicube at resolution 128 under 4 s wall
// on 2 cores and under 300 MB; the peer, a non-hierarchical RenderPark-family program,
// needs 39 s and 918 MB for a 4096-quad Cornell box on the same machine).
//
// Each configuration runs in a fresh process (this program re-executed with --child), so
// that peak memory (VmHWM) is its own. Rows are computed on demand by Southwell (one at a
// time, on the solver's thread) or, with --prefetch (the default), all at once first by
// FormFactorMatrix::computeAll on the driver's 2 threads: Southwell to 1e-4 needs nearly
// every row anyway.
//
// Error: per-surface mean radiosity (area-weighted, r + g + b) against a reference run, a
// hemicube at resolution 512 on the same mesh solved to 1e-6 (cached in the build folder
// between runs: bench_cornell_reference_<N>.txt next to the program). Printed: max and
// area-weighted mean relative error over the surfaces.
//
// Usage: bench_cornell [--threads T] [--elements N] [--no-prefetch] [--reference-resolution R]
//                      [--scene FILE]   (default: the source tree's scenes/cornell_box/cornell_box.json)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "core/driver.h"
#include "scene/scene_loader.h"

namespace {

using namespace rad;

struct Options {
    int threads = 2;
    int elements = 4096;
    bool prefetch = true;
    int reference_resolution = 512;
};

std::string g_scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
std::string scenePath() { return g_scene; }

std::string num(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    return buffer;
}

std::size_t elementsFor(const Scene& scene, double max_edge) {
    auto driver = std::make_unique<Driver>(std::make_shared<Scene>(scene), DriverOptions{}, RunContext{});
    driver->setMesher(chooseKernel<Mesher>("uniform:max_edge=" + num(max_edge), "bench"));
    return driver->mesh().size();
}

// The uniform max_edge whose mesh is closest to `target` elements (bisection on the edge).
double chooseMaxEdge(const Scene& scene, int target) {
    double lo = 0.005, hi = 0.2;  // many elements .. few
    for (int k = 0; k < 40; ++k) {
        const double mid = std::sqrt(lo * hi);
        if (elementsFor(scene, mid) > std::size_t(target)) lo = mid; else hi = mid;
    }
    const std::size_t nlo = elementsFor(scene, lo), nhi = elementsFor(scene, hi);
    return std::llabs(long(nlo) - target) < std::llabs(long(nhi) - target) ? lo : hi;
}

// --- child: one configuration, results on stdout as "key value" lines ----------------------
int runChild(const std::string& form_factors, double max_edge, int threads, bool prefetch, double tolerance) {
    const auto start = std::chrono::steady_clock::now();
    const Scene scene = loadScene(scenePath());
    const std::string name = parseKernelChoice(form_factors).name;
    if (!registry<FormFactorKernel>().find(name)) {
        std::printf("skipped form-factor kernel '%s' is not registered\n", name.c_str());
        return 0;
    }
    DriverOptions options;
    options.threads = threads;
    options.snapshot_every = 1 << 30;  // keep only the first and the last snapshot
    options.history_capacity = 4;
    Driver driver(std::make_shared<Scene>(scene), options, RunContext{});
    driver.setMesher(chooseKernel<Mesher>("uniform:max_edge=" + num(max_edge), "bench"));
    driver.setFormFactors(chooseKernel<FormFactorKernel>(form_factors, "bench"));
    driver.setSolver(chooseKernel<Solver>("southwell:tolerance=" + num(tolerance) + ",max_iterations=10000000", "bench"));
    const Mesh& mesh = driver.mesh();
    double prefetch_s = 0.0;
    if (prefetch) {
        const auto t0 = std::chrono::steady_clock::now();
        tbb::task_arena arena(threads > 0 ? threads : int(tbb::task_arena::automatic));
        arena.execute([&] { driver.formFactors().computeAll(); });
        prefetch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    const SolveSummary summary = driver.solve();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto snapshot = driver.latest();
    std::vector<double> area(mesh.surfaces.size(), 0.0), power(mesh.surfaces.size(), 0.0);
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        const Rgb& b = snapshot->radiosity[i];
        area[e.surface] += e.area;
        power[e.surface] += e.area * (b.r + b.g + b.b);
    }
    std::printf("elements %zu\n", mesh.size());
    std::printf("wall %.6f\n", wall);
    std::printf("mesh_s %.6f\nform_factors_s %.6f\nsolve_s %.6f\n", driver.times().mesh_s,
                prefetch_s + driver.times().form_factors_s, driver.times().solve_s);
    std::printf("iterations %ld\nconverged %d\nresidual %.3e\n", summary.iterations, int(summary.converged),
                summary.residual);
    std::printf("rows %zu\n", driver.formFactors().rowsComputed());
    std::printf("peak %.0f\n", peakMemoryBytes());
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("cpu %.6f\n", double(usage.ru_utime.tv_sec) + 1e-6 * double(usage.ru_utime.tv_usec) +
                                   double(usage.ru_stime.tv_sec) + 1e-6 * double(usage.ru_stime.tv_usec));
    std::printf("stats %s\n", driver.formFactors().kernel().statistics().dump().c_str());
    std::printf("surfaces %zu", mesh.surfaces.size());
    for (std::size_t s = 0; s < area.size(); ++s) std::printf(" %.17g %.17g", area[s], area[s] > 0 ? power[s] / area[s] : 0.0);
    std::printf("\n");
    return 0;
}

// --- parent -------------------------------------------------------------------------------
struct Result {
    bool ok = false, skipped = false;
    std::string skip_message, stats;
    double wall = 0, cpu = 0, mesh_s = 0, ff_s = 0, solve_s = 0, peak = 0, residual = 0;
    long iterations = 0, rows = 0, elements = 0;
    std::vector<double> area, mean;  // per surface
};

Result runConfiguration(const char* self, const std::string& form_factors, double max_edge, int threads,
                        bool prefetch, double tolerance) {
    int fds[2];
    if (pipe(fds) != 0) std::abort();
    const pid_t pid = fork();
    if (pid == 0) {
        dup2(fds[1], STDOUT_FILENO);
        close(fds[0]);
        close(fds[1]);
        const std::string e = num(max_edge), t = std::to_string(threads), tol = num(tolerance);
        execl(self, self, "--child", form_factors.c_str(), e.c_str(), t.c_str(), prefetch ? "1" : "0", tol.c_str(),
              g_scene.c_str(), static_cast<char*>(nullptr));
        std::_Exit(127);
    }
    close(fds[1]);
    std::string text;
    char buffer[4096];
    for (ssize_t got; (got = read(fds[0], buffer, sizeof buffer)) > 0;) text.append(buffer, std::size_t(got));
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    Result r;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "skipped") { r.skipped = true; std::getline(words, r.skip_message); }
        else if (key == "wall") words >> r.wall;
        else if (key == "cpu") words >> r.cpu;
        else if (key == "elements") words >> r.elements;
        else if (key == "mesh_s") words >> r.mesh_s;
        else if (key == "form_factors_s") words >> r.ff_s;
        else if (key == "solve_s") words >> r.solve_s;
        else if (key == "iterations") words >> r.iterations;
        else if (key == "residual") words >> r.residual;
        else if (key == "rows") words >> r.rows;
        else if (key == "peak") words >> r.peak;
        else if (key == "stats") std::getline(words, r.stats);
        else if (key == "surfaces") {
            std::size_t n = 0;
            words >> n;
            r.area.resize(n);
            r.mean.resize(n);
            for (std::size_t s = 0; s < n; ++s) words >> r.area[s] >> r.mean[s];
            r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
        }
    }
    if (!r.ok && !r.skipped) std::fprintf(stderr, "child for %s failed (status %d):\n%s\n", form_factors.c_str(), status, text.c_str());
    return r;
}

void compare(const Result& r, const Result& reference, double& max_error, double& mean_error) {
    max_error = 0.0;
    double weighted = 0.0, total = 0.0;
    for (std::size_t s = 0; s < r.mean.size() && s < reference.mean.size(); ++s) {
        if (reference.mean[s] <= 0.0) continue;
        const double e = std::abs(r.mean[s] / reference.mean[s] - 1.0);
        max_error = std::max(max_error, e);
        weighted += reference.area[s] * e;
        total += reference.area[s];
    }
    mean_error = total > 0 ? weighted / total : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc >= 2 && std::string(argv[1]) == "--child" && argc == 8) {
        g_scene = argv[7];
        return runChild(argv[2], std::atof(argv[3]), std::atoi(argv[4]), std::string(argv[5]) == "1", std::atof(argv[6]));
    }
    Options options;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--threads" && k + 1 < argc) options.threads = std::atoi(argv[++k]);
        else if (a == "--elements" && k + 1 < argc) options.elements = std::atoi(argv[++k]);
        else if (a == "--no-prefetch") options.prefetch = false;
        else if (a == "--scene" && k + 1 < argc) g_scene = argv[++k];
        else if (a == "--reference-resolution" && k + 1 < argc) options.reference_resolution = std::atoi(argv[++k]);
        else {
            std::fprintf(stderr, "usage: %s [--threads T] [--elements N] [--no-prefetch] [--reference-resolution R] [--scene FILE]\n", argv[0]);
            return 2;
        }
    }
    const char* self = "/proc/self/exe";
    std::string self_path;
    {
        char buffer[4096];
        const ssize_t got = readlink(self, buffer, sizeof buffer - 1);
        self_path = got > 0 ? std::string(buffer, std::size_t(got)) : std::string(argv[0]);
    }
    Scene scene;
    try {
        scene = loadScene(scenePath());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_cornell: %s\n", e.what());
        return 1;
    }
    const double max_edge = chooseMaxEdge(scene, options.elements);
    std::printf("Cornell box (both blocks), uniform:max_edge=%.5f -> %zu elements, %d threads, Southwell to 1e-4, %s\n",
                max_edge, elementsFor(scene, max_edge), options.threads,
                options.prefetch ? "rows prefetched in parallel" : "rows on demand");

    // Reference: a high-resolution hemicube on the same mesh, cached next to the program.
    const std::string cache = self_path + "_reference_" + std::to_string(options.elements) + "_" +
                              std::to_string(options.reference_resolution) + ".txt";
    Result reference;
    {
        std::ifstream in(cache);
        std::size_t n = 0;
        if (in >> n) {
            reference.area.resize(n);
            reference.mean.resize(n);
            for (std::size_t s = 0; s < n; ++s) in >> reference.area[s] >> reference.mean[s];
            reference.ok = bool(in);
        }
    }
    if (!reference.ok) {
        const std::string spec = "hemicube:resolution=" + std::to_string(options.reference_resolution);
        std::printf("computing the reference (%s, Southwell to 1e-6) ...\n", spec.c_str());
        std::fflush(stdout);
        reference = runConfiguration(self_path.c_str(), spec, max_edge, 0, true, 1e-6);
        if (reference.ok) {
            std::ofstream out(cache);
            out.precision(17);
            out << reference.area.size();
            for (std::size_t s = 0; s < reference.area.size(); ++s) out << " " << reference.area[s] << " " << reference.mean[s];
            out << "\n";
            std::printf("reference: %.2f s wall, cached in %s\n", reference.wall, cache.c_str());
        }
    } else {
        std::printf("reference: hemicube:resolution=%d, read from %s\n", options.reference_resolution, cache.c_str());
    }

    const double target_s = 4.0, target_bytes = 300e6, peer_s = 39.0, peer_bytes = 918e6;
    const std::vector<std::string> configs = {"hemicube:resolution=128", "montecarlo:strategy=hemisphere,samples=1024"};
    for (const std::string& spec : configs) {
        const Result r = runConfiguration(self_path.c_str(), spec, max_edge, options.threads, options.prefetch, 1e-4);
        if (r.skipped) {
            std::printf("%-46s skipped:%s\n", spec.c_str(), r.skip_message.c_str());
            continue;
        }
        if (!r.ok) {
            std::printf("%-46s FAILED\n", spec.c_str());
            continue;
        }
        double max_error = NAN, mean_error = NAN;
        if (reference.ok) compare(r, reference, max_error, mean_error);
        std::printf("%-46s %7.3f s wall (%.2fx the 4 s target, %.1fx faster than the peer's 39 s)  "
                    "peak %6.1f MB (%.2fx the 300 MB target, peer 918 MB)\n",
                    spec.c_str(), r.wall, r.wall / target_s, peer_s / r.wall, r.peak / 1e6, r.peak / target_bytes);
        (void)peer_bytes;
        std::printf("%-46s   cpu %.3f s (user + system; the machine's load makes wall times noisy)\n", "", r.cpu);
        std::printf("%-46s   mesh %.3f s, form factors %.3f s, solve %.3f s; %ld shots, %ld of %ld rows, residual %.2e\n", "",
                    r.mesh_s, r.ff_s, r.solve_s, r.iterations, r.rows, r.elements, r.residual);
        std::printf("%-46s   per-surface mean radiosity vs reference: max %.2f%%, area-weighted %.2f%%\n", "",
                    100 * max_error, 100 * mean_error);
        if (!r.stats.empty()) std::printf("%-46s   statistics:%s\n", "", r.stats.c_str());
        std::fflush(stdout);
    }
    return 0;
}
