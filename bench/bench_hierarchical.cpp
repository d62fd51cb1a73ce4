// Hierarchical radiosity on the Cornell box (scenes/cornell_box/cornell_box.json), issue 11's
// targets, each beside a baseline run in the same process tree:
//
// 1. The whole `radiosity solve` process with `hierarchical` (median of --repeats; outputs
//    included), roots from the discontinuity mesher cutting the floor along the blocks' contact
//    (D0) and nothing else. Printed: time, peak memory, leaves, links per leaf, and the worst and
//    area-weighted mean surface error against the path-traced reference (run.json's error
//    block). Targets: worst <= 2%, mean <= 0.5%, <= 0.2 s, <= 10 links per leaf. The baseline:
//    the default pipeline (uniform 0.05, hemicube, southwell) timed the same way, and the peer
//    figures of RenderPark's C++ port (rpkCpp) measured on this machine (issue 11's table).
// 2. 50,000 leaves (the Cornell box finely refined: --epsilon-50k, --min-area-50k): time and
//    peak memory of the whole process. Target: within 2 GB and 60 s.
//
//   bench_hierarchical [--repeats K] [--threads N] [--solver SPEC] [--skip-50k]
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_process.h"

using namespace rad;

namespace {

struct Options {
    int repeats = 3;
    int threads = 0;
    bool skip_large = false;
    // The variation oracle with 32 visibility rays (12,161 links, 9.87 per leaf, worst 0.88%, mean 0.456%,
    // where BF needs 105,300 links for 1.32%, 0.472%; tests/test_hierarchical.cpp); --solver
    // hierarchical for the lecture's BF oracle.
    std::string solver = "hierarchical:oracle=variation,epsilon=4e-5,visibility_rays=32";
    std::string large_solver = "hierarchical:epsilon=2e-7,min_area=5e-7";
    std::string roots = "discontinuity:max_edge=1,vertex_edge=false,edge_vertex=false";
    std::string scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
};

std::vector<std::string> solveArgs(const Options& o, const std::string& mesher, const std::string& solver,
                                   const std::string& form_factors = "") {
    std::vector<std::string> args = {o.scene, "--mesher", mesher, "--solver", solver};
    if (!form_factors.empty()) args.insert(args.end(), {"--form-factors", form_factors});
    if (o.threads > 0) args.insert(args.end(), {"--threads", std::to_string(o.threads)});
    return args;
}

double errorOf(const bench::Process& p, const char* key) {
    return p.report.value("error", nlohmann::json::object()).value(key, NAN);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--repeats" && k + 1 < argc) o.repeats = std::atoi(argv[++k]);
        else if (a == "--threads" && k + 1 < argc) o.threads = std::atoi(argv[++k]);
        else if (a == "--solver" && k + 1 < argc) o.solver = argv[++k];
        else if (a == "--skip-50k") o.skip_large = true;
        else {
            std::fprintf(stderr, "usage: bench_hierarchical [--repeats K] [--threads N] [--solver SPEC] [--skip-50k]\n");
            return 2;
        }
    }
    const auto radiosity = bench::radiosityBeside(argv[0]);
    if (!radiosity) {
        std::fprintf(stderr, "bench_hierarchical: the `radiosity` program is not beside this one (build it too)\n");
        return 1;
    }
    bool pass = true;
    // 1. The Cornell box, against the default pipeline.
    const bench::Process baseline =
        bench::medianSolve(*radiosity, solveArgs(o, "uniform:max_edge=0.05", "southwell", "hemicube"), o.repeats, "bench_hierarchical");
    const bench::Process run = bench::medianSolve(*radiosity, solveArgs(o, o.roots, o.solver), o.repeats, "bench_hierarchical");
    for (const bench::Process* p : {&baseline, &run})
        if (!p->ok) {
            std::fprintf(stderr, "bench_hierarchical: radiosity solve failed: %s\n", p->failure.c_str());
            return 1;
        }
    const nlohmann::json stats = run.report.value("solver_statistics", nlohmann::json::object());
    const double worst = errorOf(run, "surface_max"), mean = errorOf(run, "surface_mean");
    const double links_per_leaf = stats.value("links_per_leaf", NAN);
    std::printf("baseline: uniform:max_edge=0.05 + hemicube + southwell: %ld elements, %.3f s whole process, peak %.0f MB, "
                "worst %.2f%%, mean %.3f%%\n",
                baseline.report.value("elements", 0L), baseline.wall, baseline.report.value("peak_memory_bytes", 0.0) / 1e6,
                100 * errorOf(baseline, "surface_max"), 100 * errorOf(baseline, "surface_mean"));
    const bool time_ok = run.wall <= 0.2, worst_ok = worst <= 0.02, mean_ok = mean <= 0.005, links_ok = links_per_leaf <= 10.0;
    std::printf("hierarchical: --mesher %s --solver %s: %ld roots, %ld leaves, %ld links (%.1f per leaf, target <= 10 %s), "
                "%.3f s whole process (median of %d; %.2f x the baseline's time; target <= 0.2 s %s), peak %.0f MB, "
                "worst %.2f%% (%s; target <= 2%% %s), mean %.3f%% (target <= 0.5%% %s)\n",
                o.roots.c_str(), o.solver.c_str(), stats.value("roots", 0L), stats.value("leaves", 0L), stats.value("links", 0L),
                links_per_leaf, links_ok ? "PASS" : "FAIL", run.wall, o.repeats, run.wall / baseline.wall,
                time_ok ? "PASS" : "FAIL", run.report.value("peak_memory_bytes", 0.0) / 1e6, 100 * worst,
                run.report.value("error", nlohmann::json::object()).value("worst_surface", std::string("?")).c_str(),
                worst_ok ? "PASS" : "FAIL", 100 * mean, mean_ok ? "PASS" : "FAIL");
    std::printf("peer (rpkCpp on this machine, issue 11): hierarchical Galerkin default: 3,059 leaves, 0.29 s, 16 MB, "
                "worst 7.5%%, mean 0.59%%; link error 1e-7: 34,292 leaves, 7.0 s, 172 MB, worst 7.0%%, mean 0.40%%\n");
    pass = pass && time_ok && worst_ok && mean_ok && links_ok;
    // 2. 50k leaves.
    if (!o.skip_large) {
        const bench::Process large = bench::medianSolve(*radiosity, solveArgs(o, o.roots, o.large_solver), 1, "bench_hierarchical");
        if (!large.ok) {
            std::fprintf(stderr, "bench_hierarchical: the 50k-leaf run failed: %s\n", large.failure.c_str());
            return 1;
        }
        const nlohmann::json big = large.report.value("solver_statistics", nlohmann::json::object());
        const double bytes = large.report.value("peak_memory_bytes", 0.0);
        const long leaves = big.value("leaves", 0L);
        const bool ok = leaves >= 50000 && bytes <= 2e9 && large.wall <= 60.0;
        std::printf("50k leaves: --solver %s: %ld leaves, %ld links (%.1f per leaf), %.1f s whole process (target <= 60 s), "
                    "peak %.0f MB (target <= 2 GB), worst %.2f%%, mean %.3f%% %s\n",
                    o.large_solver.c_str(), leaves, big.value("links", 0L), big.value("links_per_leaf", NAN), large.wall,
                    bytes / 1e6, 100 * errorOf(large, "surface_max"), 100 * errorOf(large, "surface_mean"),
                    ok ? "PASS" : (leaves < 50000 ? "FAIL (fewer than 50k leaves)" : "FAIL"));
        pass = pass && ok;
    }
    std::printf("%s\n", pass ? "PASS" : "FAIL");
    return pass ? 0 : 1;
}
