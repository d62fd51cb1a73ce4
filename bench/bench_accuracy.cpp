// bench_accuracy: the lecture's trade-off in one number. On the Cornell box, for each method
// of the shipped study (studies/cornell_box.json), the time of the whole `radiosity solve` to
// reach 10%, 3% and 1% worst per-face error (a block's five sides apart) and 3% and 1% mean probe error, each beside the
// time the reference path tracer needs for the same error, measured in the same run on the
// same probes and surfaces. Radiosity pays once for every point of the scene; the path tracer
// pays per point. The study's final-gathering runs pay per point too (one more bounce at each
// probe: direct light by shadow rays, the coarse solution gathered by hemisphere rays), and
// their time at the probes is in their whole-process time, as the tracer's is in its.
//
// Both are timed as whole processes, as a user waits for them: radiosity's runs as the study
// times them (start-up, scene, reading the reference, writing the outputs included), the
// tracer as `radiosity reference` (start-up, scene, writing its file included; its paths' part
// measured in this process and scaled to the target, see tracerProcessTime). The in-process
// tracer time, which leaves its fixed 25 ms or so out, is printed beside it.
//
// Targets (issue 10): the best radiosity configuration reaches 3% mean probe error at least 5x
// faster than the path tracer, and 3% worst per-face error in under 1 s.
//
//   bench_accuracy [--study FILE] [--out DIR] [--reuse]     (--reuse: keep the runs of an earlier study)
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "accuracy/error_measure.h"
#include "accuracy/path_tracer.h"
#include "bench_process.h"
#include "io/output.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;
using namespace rad;

namespace {

using Row = std::map<std::string, std::string>;

double number(const Row& row, const std::string& column) {
    const auto found = row.find(column);
    if (found == row.end() || found->second.empty()) return std::nan("");
    return std::strtod(found->second.c_str(), nullptr);
}

// The path tracer's own error, in the study's measures, against the shipped reference: its
// estimates at the same probes (same seed, same positions) and of the same surface means.
struct TracerPoint {
    double seconds, cpu_seconds, worst, probe_l1;  // worst: over faces where the reference has them
};

double cpuSeconds() {  // this process, every thread
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

TracerPoint traceAt(const Scene& scene, const Reference& truth, long paths_per_probe, long surface_paths) {
    PathTracerOptions options;
    options.seed = 7;        // not the shipped reference's seed: independent noise,
    options.probe_seed = 1;  // at the shipped reference's probes (it was made with seed 1)
    options.probes_per_surface = int(truth.probes.size() / std::max<std::size_t>(1, truth.surfaces.size()));
    options.paths_per_probe = paths_per_probe;
    options.min_paths_per_surface = surface_paths;
    options.max_paths_per_surface = surface_paths;
    options.target_relative_error = 1e-9;  // exactly surface_paths per surface
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = cpuSeconds();
    const Reference traced = computeReference(scene, options, RunContext{});
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu_seconds = cpuSeconds() - cpu_start;
    // Its errors: face (else surface) means and probes against the shipped reference.
    double worst = 0.0;
    auto worstOf = [&](const auto& truths, const auto& estimates) {
        for (std::size_t s = 0; s < truths.size() && s < estimates.size(); ++s)
            for (int c = 0; c < 3; ++c)
                if (truths[s].mean[c] > 0.0)
                    worst = std::max(worst, std::abs(estimates[s].mean[c] - truths[s].mean[c]) / truths[s].mean[c]);
    };
    if (!truth.faces.empty()) worstOf(truth.faces, traced.faces);
    else worstOf(truth.surfaces, traced.surfaces);
    double weighted = 0.0, weights = 0.0;
    std::vector<int> per_surface(truth.surfaces.size(), 0);
    for (const ReferenceProbe& p : truth.probes) ++per_surface[std::size_t(p.surface)];
    for (std::size_t k = 0; k < truth.probes.size() && k < traced.probes.size(); ++k) {
        const ReferenceProbe &t = truth.probes[k], &p = traced.probes[k];
        const double sum = t.radiosity.r + t.radiosity.g + t.radiosity.b;
        if (!(sum > 0.0)) continue;
        const double w = truth.surfaces[std::size_t(t.surface)].area / per_surface[std::size_t(t.surface)];
        weighted += w * (std::abs(p.radiosity.r - t.radiosity.r) + std::abs(p.radiosity.g - t.radiosity.g) +
                         std::abs(p.radiosity.b - t.radiosity.b)) / sum;
        weights += w;
    }
    return {seconds, cpu_seconds, worst, weights > 0 ? weighted / weights : 0.0};
}

}  // namespace

int main(int argc, char** argv) {
    std::string study = std::string(RAD_SOURCE_DIR) + "/studies/cornell_box.json";
    std::string out = "bench-accuracy";
    bool reuse = false;
    for (int k = 1; k < argc; ++k) {
        if (!std::strcmp(argv[k], "--study") && k + 1 < argc) study = argv[++k];
        else if (!std::strcmp(argv[k], "--out") && k + 1 < argc) out = argv[++k];
        else if (!std::strcmp(argv[k], "--reuse")) reuse = true;
        else {
            std::fprintf(stderr, "usage: bench_accuracy [--study FILE] [--out DIR] [--reuse]\n");
            return 2;
        }
    }
    const auto found = bench::radiosityBeside(argv[0]);
    if (!found) {
        std::fprintf(stderr, "bench_accuracy: no radiosity program beside this benchmark\n");
        return 2;
    }
    const fs::path radiosity = *found;
    const std::string command = radiosity.string() + " study " + study + " --out " + out + (reuse ? "" : " --fresh");
    std::printf("running the study: %s\n", command.c_str());
    std::fflush(stdout);
    if (std::system(command.c_str()) != 0) {
        std::fprintf(stderr, "bench_accuracy: the study failed\n");
        return 1;
    }
    const auto rows = readCsvRows(fs::path(out) / "study.csv");
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const Reference truth = readReference(defaultReferencePath(scene));

    // The path tracer at growing budgets, timed separately for the probes (few surface paths) and for
    // the surface means (one path per probe), until it is below every target or at 2^20 paths.
    std::printf("\nreference path tracer (seed 7) against the shipped reference:\n");
    std::printf("%-10s %12s %10s %9s %14s %12s\n", "part", "paths", "time (s)", "CPU (s)", "worst face", "probe mean");
    std::vector<TracerPoint> probe_runs, surface_runs;
    for (long paths = 16; paths <= (1L << 20); paths *= 4) {
        const TracerPoint p = traceAt(scene, truth, paths, 16);
        probe_runs.push_back(p);
        std::printf("%-10s %12ld %10.3f %9.3f %14s %11.2f%%\n", "probes", paths, p.seconds, p.cpu_seconds, "-",
                    100 * p.probe_l1);
        std::fflush(stdout);
        if (p.probe_l1 < 0.01 || p.seconds > 60) break;
    }
    for (long paths = 64; paths <= (1L << 22); paths *= 4) {
        const TracerPoint p = traceAt(scene, truth, 1, paths);
        surface_runs.push_back(p);
        std::printf("%-10s %12ld %10.3f %9.3f %13.2f%% %12s\n", "surfaces", paths, p.seconds, p.cpu_seconds,
                    100 * p.worst, "-");
        std::fflush(stdout);
        if (p.worst < 0.01 || p.seconds > 60) break;
    }
    // The time the tracer needs for an error. Its budgets grow 4x at a time, so the first budget
    // that reached the error may have paid up to 4x too much: its time is scaled down to the
    // target, by the tracer's own law (error ~ 1 / sqrt(paths), time ~ paths):
    //     t(target) = t_k (e_k / target)^2  <=  t_k.
    // That is the tracer's best case, so the ratio below does not flatter radiosity.
    // The first budget that reached `target`, and the law's factor (e_k / target)^2 down to it.
    auto firstReaching = [&](double target, bool probes) -> std::pair<const TracerPoint*, double> {
        for (const TracerPoint& p : probes ? probe_runs : surface_runs) {
            const double error = probes ? p.probe_l1 : p.worst;
            if (error <= target) return {&p, (error / target) * (error / target)};
        }
        return {nullptr, 0.0};
    };
    auto tracerTime = [&](double target, bool probes, bool cpu = false) {
        const auto [p, scale] = firstReaching(target, probes);
        return p ? (cpu ? p->cpu_seconds : p->seconds) * scale : std::nan("");
    };
    // The tracer timed as radiosity's runs are: a whole process, `radiosity reference`, which
    // pays start-up (Embree and TBB loaded), scene loading, its Embree scene and writing its file
    // whatever its paths, as `radiosity solve` pays start-up, reading the reference and writing
    // its outputs. That fixed part is the whole process at the smallest budget (one path per
    // probe, 16 per surface; the median of 5, timed from outside as the study times its runs);
    // the paths' part is the in-process time above less the in-process time at that budget,
    // scaled by the same law:
    //     T(target) = P_smallest + (t_k - t_smallest) (e_k / target)^2.
    const fs::path work = fs::temp_directory_path() / ("bench_accuracy." + std::to_string(getpid()));
    fs::create_directories(work);
    std::vector<double> smallest_process;
    for (int k = 0; k < 5; ++k) {
        const bench::Process run = bench::runProgram(
            radiosity, {"reference", scene.path, "--out", (work / "reference.json").string(), "--force", "--quiet",
                        "--seed", "7", "--paths-per-probe", "1", "--min-paths", "16", "--max-paths", "16"},
            work / "log.txt");
        if (!run.ok) {
            std::fprintf(stderr, "bench_accuracy: radiosity reference failed: %s\n", run.failure.c_str());
            return 1;
        }
        smallest_process.push_back(run.wall);
    }
    fs::remove_all(work);
    std::sort(smallest_process.begin(), smallest_process.end());
    const double process_fixed = smallest_process[smallest_process.size() / 2];
    double inprocess_fixed = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) inprocess_fixed = std::min(inprocess_fixed, traceAt(scene, truth, 1, 16).seconds);
    std::printf("\n`radiosity reference` as a whole process at 1 path per probe, 16 per surface: %.3f s (median of 5); "
                "in process %.3f s\n", process_fixed, inprocess_fixed);
    auto tracerProcessTime = [&](double target, bool probes) {
        const auto [p, scale] = firstReaching(target, probes);
        return p ? process_fixed + std::max(0.0, p->seconds - inprocess_fixed) * scale : std::nan("");
    };

    std::map<std::string, bool> methods;
    for (const Row& row : rows) methods[row.at("method")] = true;
    struct Target {
        const char* column;
        const char* label;
        double value;
    };
    // "worst": the study's worst face (worst surface for a reference without faces).
    const Target targets[] = {{"worst", "worst face", 0.10}, {"worst", "worst face", 0.03},
                              {"worst", "worst face", 0.01}, {"probe_l1", "probe mean", 0.03},
                              {"probe_l1", "probe mean", 0.01}};
    std::printf("\ntime of the whole radiosity solve to reach each error (fastest run of the study), beside the path "
                "tracer's:\n");
    std::printf("%-50s", "method");
    for (const Target& t : targets) std::printf(" %12s %3.0f%%", t.label, 100 * t.value);
    std::printf("\n");
    double best_probe_3 = std::nan(""), best_surface_3 = std::nan("");
    for (const auto& [method, unused] : methods) {
        std::printf("%-50s", method.c_str());
        for (const Target& t : targets) {
            double best = std::nan("");
            for (const Row& row : rows)
                if (row.at("method") == method && row.at("status") == "ok" && number(row, t.column) <= t.value &&
                    !(number(row, "wall_s") >= best))
                    best = number(row, "wall_s");
            if (std::isnan(best)) std::printf(" %17s", "not reached");
            else std::printf(" %15.2f s", best);
            if (std::isnan(best)) continue;
            if (t.value == 0.03 && !std::strcmp(t.column, "probe_l1") && !(best >= best_probe_3)) best_probe_3 = best;
            if (t.value == 0.03 && !std::strcmp(t.column, "worst") && !(best >= best_surface_3)) best_surface_3 = best;
        }
        std::printf("\n");
    }
    std::printf("%-50s", "path tracer, in process (same probes, scaled)");
    for (const Target& t : targets) {
        const double s = tracerTime(t.value, !std::strcmp(t.column, "probe_l1"));
        if (std::isnan(s)) std::printf(" %17s", "not reached");
        else std::printf(" %15.3f s", s);
    }
    std::printf("\n%-50s", "path tracer, whole process (radiosity reference)");
    for (const Target& t : targets) {
        const double s = tracerProcessTime(t.value, !std::strcmp(t.column, "probe_l1"));
        if (std::isnan(s)) std::printf(" %17s", "not reached");
        else std::printf(" %15.3f s", s);
    }
    std::printf("\n\n");
    // The target compares like with like: radiosity's whole process against the tracer's.
    const double tracer_probe_3 = tracerProcessTime(0.03, true);
    const double ratio = tracer_probe_3 / best_probe_3;
    std::printf("3%% mean probe error against the tracer in process (start-up, scene and output not counted for it, "
                "counted for radiosity): %.3f s / %.3f s = %.1fx\n",
                tracerTime(0.03, true), best_probe_3, tracerTime(0.03, true) / best_probe_3);
    // The same in CPU seconds (every thread; radiosity's whole process, from the study's rows),
    // which a loaded machine disturbs less than the wall clock.
    double best_probe_3_cpu = std::nan("");
    for (const Row& row : rows)
        if (row.at("status") == "ok" && number(row, "probe_l1") <= 0.03 && !(number(row, "cpu_s") >= best_probe_3_cpu))
            best_probe_3_cpu = number(row, "cpu_s");
    const double tracer_probe_3_cpu = tracerTime(0.03, true, true);
    std::printf("3%% mean probe error in CPU seconds: radiosity %.3f s, path tracer %.3f s: %.1fx\n", best_probe_3_cpu,
                tracer_probe_3_cpu, tracer_probe_3_cpu / best_probe_3_cpu);
    const bool probe_ok = ratio >= 5.0;
    const bool surface_ok = best_surface_3 < 1.0;
    std::printf("3%% mean probe error, whole processes: radiosity %.3f s, path tracer %.3f s: %.1fx faster (target >= 5x): %s\n",
                best_probe_3, tracer_probe_3, ratio, probe_ok ? "PASS" : "FAIL");
    std::printf("3%% worst face error: radiosity %.2f s (target < 1 s): %s\n", best_surface_3,
                surface_ok ? "PASS" : "FAIL");
    return probe_ok && surface_ok ? 0 : 1;
}
