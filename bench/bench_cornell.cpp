// bench_cornell: what a user waits for. The Cornell box with both blocks, meshed uniformly
// into about 4096 elements, solved by the whole `radiosity solve` command (load, mesh, form
// factors, Southwell to a residual of 1e-4, output files, error against the reference) for
// the occluding form-factor kernels: hemicube:resolution=128 and
// montecarlo:strategy=hemisphere,samples=1024.
//
// How it is measured: each run is the `radiosity` binary next to this program, started as
// a child process (fork + execv) with
//   radiosity solve SCENE --mesher uniform:max_edge=E --form-factors K
//             --solver southwell:tolerance=1e-4 --threads T --out TMPDIR/out --force --quiet
// and timed from outside: wall clock from before fork to after wait4, CPU (user + system)
// and peak memory (ru_maxrss) from wait4's rusage. Nothing is cached between runs. Each
// figure is the median of --repeats runs (3). The inside view comes from TMPDIR/out/run.json:
// elements, times_s (mesh, form factors, solve, output) and its "error" block, written when
// the scene has a path-traced reference (scenes/cornell_box/reference.json): the worst
// surface's relative error (error.surface_max), the area-weighted mean over the surfaces
// (error.surface_mean) and the probes' error of the Gouraud display (error.probe_smooth_l1).
// max_edge is the uniform edge whose mesh is closest to --elements (bisection, counted in
// this process; 4096 gives about 4,100 elements); --max-edge sets it directly.
//
// Targets (issue 3), checked on the whole process: hemicube:resolution=128 under 4 s wall on
// 2 threads and under 300 MB peak. PASS/FAIL is printed; the exit status is 1 when a target
// is missed or a run fails. The peer figures printed after ours are RenderPark's C++ port
// (rpkCpp), measured once on this machine on the same scene, the same way (whole process,
// median of 3, errors against a path-traced reference); our fastest line is given as a
// ratio to its first row. The machine is shared: wall times are noisy, CPU times less so.
//
// Usage: bench_cornell [--threads T] [--elements N | --max-edge E] [--repeats N]
//                      [--scene FILE]   (default: the source tree's scenes/cornell_box/cornell_box.json)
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
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_process.h"
#include "core/driver.h"
#include "scene/scene_loader.h"

namespace {

using namespace rad;
namespace fs = std::filesystem;

struct Options {
    int threads = 2;
    int elements = 4096;
    double max_edge = 0;  // 0: chosen from `elements`
    int repeats = 3;
};

std::string g_scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";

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

double median(std::vector<double> values) {
    if (values.empty()) return NAN;
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// --- one `radiosity solve` process ---------------------------------------------------------
using Run = bench::Process;

Run runSolve(const fs::path& radiosity, const std::vector<std::string>& arguments, const fs::path& work) {
    std::vector<std::string> args = {g_scene};
    args.insert(args.end(), arguments.begin(), arguments.end());
    return bench::runSolve(radiosity, args, work);
}

double number(const nlohmann::json& j, const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
}

// --- one configuration: the median of the repeats ------------------------------------------
struct Result {
    std::string spec;
    bool ok = false, skipped = false;
    std::string message;
    std::vector<double> walls;
    double wall = 0, cpu = 0, peak = 0;
    nlohmann::json report;  // run.json of the run with the median wall time
};

Result measure(const fs::path& radiosity, const std::string& spec, double max_edge, const Options& options,
               const fs::path& work) {
    Result result;
    result.spec = spec;
    const std::string name = parseKernelChoice(spec).name;
    if (!registry<FormFactorKernel>().find(name)) {
        result.skipped = true;
        result.message = "form-factor kernel '" + name + "' is not registered";
        return result;
    }
    const std::vector<std::string> arguments = {"--mesher", "uniform:max_edge=" + num(max_edge),
                                                "--form-factors", spec,
                                                "--solver", "southwell:tolerance=1e-4",
                                                "--threads", std::to_string(options.threads)};
    std::vector<Run> runs;
    for (int k = 0; k < options.repeats; ++k) {
        Run run = runSolve(radiosity, arguments, work);
        if (!run.ok) {
            result.message = run.failure;
            return result;
        }
        runs.push_back(std::move(run));
    }
    std::vector<double> cpus, peaks;
    for (const Run& run : runs) {
        result.walls.push_back(run.wall);
        cpus.push_back(run.cpu);
        peaks.push_back(run.peak);
    }
    result.wall = median(result.walls);
    result.cpu = median(cpus);
    result.peak = median(peaks);
    std::vector<std::size_t> order(runs.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return runs[a].wall < runs[b].wall; });
    result.report = runs[order[order.size() / 2]].report;
    result.ok = true;
    return result;
}

const char* verdict(bool pass) { return pass ? "PASS" : "FAIL"; }

// RenderPark's C++ port on the same scene, measured once on this machine.
struct Peer {
    const char *method, *leaves, *time, *memory, *worst, *mean;
    double time_s;
};
const Peer kPeers[] = {
    {"hierarchical Galerkin, default", "3,059", "0.29 s", "16 MB", "7.5%", "0.59%", 0.29},
    {"hierarchical, link error 1e-7", "34,292", "7.0 s", "172 MB", "7.0%", "0.40%", 7.0},
    {"stochastic Jacobi (hierarchical), 100 rays/unit", "827", "0.18 s", "9 MB", "8.8%", "0.91%", 0.18},
    {"random walk, 4k elements", "3,997", "9.3 s", "46 MB", "2.1%", "0.25%", 9.3},
    {"Galerkin Gauss-Seidel, 4k elements, no hierarchy, occlusion fixed", "3,997", "141 s", "1.2 GB", "7.8%", "1.7%",
     141.0},
};

}  // namespace

int main(int argc, char** argv) {
    Options options;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--threads" && k + 1 < argc) options.threads = std::atoi(argv[++k]);
        else if (a == "--elements" && k + 1 < argc) options.elements = std::atoi(argv[++k]);
        else if (a == "--max-edge" && k + 1 < argc) options.max_edge = std::atof(argv[++k]);
        else if (a == "--repeats" && k + 1 < argc) options.repeats = std::atoi(argv[++k]);
        else if (a == "--scene" && k + 1 < argc) g_scene = argv[++k];
        else {
            std::fprintf(stderr, "usage: %s [--threads T] [--elements N | --max-edge E] [--repeats N] [--scene FILE]\n",
                         argv[0]);
            return 2;
        }
    }
    if (options.repeats < 1 || options.threads < 0 || options.elements < 1 || options.max_edge < 0) {
        std::fprintf(stderr, "bench_cornell: --repeats and --elements take a positive number, --threads and --max-edge "
                             "one that is not negative\n");
        return 2;
    }
    const auto found = bench::radiosityBeside(argv[0]);
    if (!found) {
        std::fprintf(stderr, "bench_cornell: no radiosity beside this benchmark (build the `radiosity` target too)\n");
        return 1;
    }
    const fs::path radiosity = *found;
    Scene scene;
    try {
        scene = loadScene(g_scene);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_cornell: %s\n", e.what());
        return 1;
    }
    const double max_edge = options.max_edge > 0 ? options.max_edge : chooseMaxEdge(scene, options.elements);
    const std::size_t elements = elementsFor(scene, max_edge);

    std::string work_name = (fs::temp_directory_path() / "bench_cornell.XXXXXX").string();
    if (!mkdtemp(work_name.data())) {
        std::fprintf(stderr, "bench_cornell: cannot create a folder like %s\n", work_name.c_str());
        return 1;
    }
    const fs::path work = work_name;

    std::printf("Cornell box (both blocks), uniform:max_edge=%.5f -> %zu elements, %d threads, Southwell to 1e-4\n",
                max_edge, elements, options.threads);
    std::printf("each line: the whole `%s solve` process timed from outside, median of %d run%s "
                "(the machine is shared and noisy: wall times vary)\n",
                radiosity.c_str(), options.repeats, options.repeats == 1 ? "" : "s");

    const double target_s = 4.0, target_bytes = 300e6;
    const std::string target_spec = "hemicube:resolution=128";
    const std::vector<std::string> configs = {target_spec, "montecarlo:strategy=hemisphere,samples=1024"};
    bool all_pass = true, target_checked = false;
    const Result* best = nullptr;
    std::vector<Result> results;
    results.reserve(configs.size());
    for (const std::string& spec : configs) {
        results.push_back(measure(radiosity, spec, max_edge, options, work));
        const Result& r = results.back();
        if (r.skipped) {
            std::printf("%-46s skipped: %s\n", spec.c_str(), r.message.c_str());
            continue;
        }
        if (!r.ok) {
            std::printf("%-46s FAILED: %s\n", spec.c_str(), r.message.c_str());
            all_pass = false;
            continue;
        }
        if (!best || r.wall < best->wall) best = &r;
        std::string time_verdict, memory_verdict;
        if (spec == target_spec) {
            const bool time_ok = r.wall < target_s, memory_ok = r.peak < target_bytes;
            all_pass = all_pass && time_ok && memory_ok;
            target_checked = true;
            time_verdict = std::string(" ") + verdict(time_ok);
            memory_verdict = std::string(" ") + verdict(memory_ok);
        }
        std::printf("%-46s %7.3f s wall (%.2fx the 4 s target)%s  peak %6.1f MB (%.2fx the 300 MB target)%s\n",
                    spec.c_str(), r.wall, r.wall / target_s, time_verdict.c_str(), r.peak / 1e6, r.peak / target_bytes,
                    memory_verdict.c_str());
        std::string walls;
        for (double w : r.walls) {
            char buffer[32];
            std::snprintf(buffer, sizeof buffer, "%s%.3f", walls.empty() ? "" : ", ", w);
            walls += buffer;
        }
        std::printf("%-46s   cpu %.3f s (user + system); walls %s s\n", "", r.cpu, walls.c_str());
        const nlohmann::json& j = r.report;
        const nlohmann::json times = j.value("times_s", nlohmann::json::object());
        std::printf("%-46s   run.json: %ld elements; mesh %.3f s, form factors %.3f s, solve %.3f s, output %.3f s; "
                    "%ld shots, %ld rows, residual %.2e; its own peak %.1f MB\n",
                    "", j.value("elements", 0L), number(times, "mesh"), number(times, "form_factors"),
                    number(times, "solve"), number(times, "output"), j.value("iterations", 0L),
                    j.value("form_factor_rows_computed", 0L), number(j, "residual"),
                    number(j, "peak_memory_bytes") / 1e6);
        if (j.contains("error") && j["error"].is_object()) {
            const nlohmann::json& e = j["error"];
            std::printf("%-46s   error vs the path-traced reference: worst surface %.2f%% (%s%s), area-weighted mean "
                        "%.2f%%, probes (Gouraud) %.2f%%\n",
                        "", 100 * number(e, "surface_max"), e.value("worst_surface", std::string("?")).c_str(),
                        e.value("surface_max_at_reference_noise", false) ? ", at the reference's noise" : "",
                        100 * number(e, "surface_mean"), 100 * number(e, "probe_smooth_l1"));
        } else {
            std::printf("%-46s   error: not measured (no reference beside the scene)\n", "");
        }
        if (j.contains("form_factor_statistics") && !j["form_factor_statistics"].empty())
            std::printf("%-46s   statistics: %s\n", "", j["form_factor_statistics"].dump().c_str());
        std::fflush(stdout);
    }
    std::error_code error;
    fs::remove_all(work, error);

    std::printf("\npeer: rpkCpp (RenderPark's C++ port), same scene, measured on this machine "
                "(whole process, median of 3, errors against a path-traced reference):\n");
    std::printf("  %-66s %7s %8s %8s %6s %6s\n", "rpkCpp method", "leaves", "time", "memory", "worst", "mean");
    for (const Peer& p : kPeers)
        std::printf("  %-66s %7s %8s %8s %6s %6s\n", p.method, p.leaves, p.time, p.memory, p.worst, p.mean);
    if (best) {
        const nlohmann::json& e = best->report.value("error", nlohmann::json::object());
        std::printf("ours, fastest (%s): %.3f s = %.1fx the time of rpkCpp's %s (%s); worst %.1f%% vs %s, mean %.2f%% "
                    "vs %s\n",
                    best->spec.c_str(), best->wall, best->wall / kPeers[0].time_s, kPeers[0].method, kPeers[0].time,
                    100 * number(e, "surface_max"), kPeers[0].worst, 100 * number(e, "surface_mean"), kPeers[0].mean);
    }
    all_pass = all_pass && target_checked;
    std::printf("targets (%s: 4 s wall, 300 MB, whole process): %s%s\n", target_spec.c_str(), verdict(all_pass),
                target_checked ? "" : " (not measured)");
    return all_pass ? 0 : 1;
}
