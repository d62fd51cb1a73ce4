// bench_meshing: what a mesh that follows the light buys. On the Cornell box, for each mesher
// (uniform, discontinuity, and adaptive when it is registered), max_edge is swept downwards
// (x 0.8 a step, from --start) until the mean smooth probe error (Gouraud display against
// scenes/cornell_box/reference.json, accuracy/error_measure.h) is below 1%, or the mesh would
// pass --max-elements (predicted; built, for a mesher that cannot predict; at most 16 steps).
// Each step is a whole pipeline in this process (mesh, hemicube:resolution=128 form factors,
// southwell:tolerance=1e-5), timed on the wall clock; printed: elements, time, worst surface
// error, the blocks' worst surface error, probe L1.
//
// Also printed: the same comparison at 3% and 2%, levels both reach within the default cap.
// Targets (issue 12): discontinuity reaches 1% probe error with at most half the elements of
// uniform; discontinuity's worst error on the blocks' sides is below 1% there (or at its finest
// mesh when 1% is not reached). PASS/FAIL is printed; exit status 1 when a target is missed.
//
// Usage: bench_meshing [--start E] [--max-elements N] [--threads T]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "accuracy/error_measure.h"
#include "core/driver.h"
#include "scene/scene_loader.h"

using namespace rad;

namespace {

struct Step {
    double max_edge = 0;
    std::size_t elements = 0;
    double seconds = 0;
    double worst = 0, blocks = 0, probes = 0;
};

struct Sweep {
    std::string mesher;
    std::vector<Step> steps;
    const Step* reached = nullptr;  // the first step below 1% probe error
};

Step run(const std::shared_ptr<Scene>& scene, const Reference& reference, const std::string& mesher, double max_edge,
         int threads) {
    DriverOptions options;
    options.threads = threads;
    const auto start = std::chrono::steady_clock::now();
    Driver driver(scene, options, RunContext{});
    char spec[128];
    std::snprintf(spec, sizeof spec, "%s:max_edge=%.6g", mesher.c_str(), max_edge);
    driver.setMesher(chooseKernel<Mesher>(spec, "bench"));
    driver.setFormFactors(chooseKernel<FormFactorKernel>("hemicube:resolution=128", "bench"));
    driver.setSolver(chooseKernel<Solver>("southwell:tolerance=1e-5", "bench"));
    driver.solve();
    Step step;
    step.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    step.max_edge = max_edge;
    step.elements = driver.mesh().size();
    const ErrorReport report = measureError(driver.mesh(), driver.latest()->radiosity, reference);
    step.worst = report.surface_max;
    step.probes = report.probe_smooth_l1;
    for (const SurfaceError& s : report.surfaces)
        if (s.name == "short_block" || s.name == "tall_block") step.blocks = std::max(step.blocks, s.worst_channel);
    return step;
}

}  // namespace

int main(int argc, char** argv) {
    double start = 0.1;
    double max_elements = 10000;
    int threads = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--start")) start = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--max-elements")) max_elements = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
        else {
            std::fprintf(stderr, "bench_meshing: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    try {
        auto scene = std::make_shared<Scene>(loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json"));
        const Reference reference = readReference(defaultReferencePath(*scene));
        std::vector<std::string> meshers{"uniform", "discontinuity"};
        if (registry<Mesher>().find("adaptive")) meshers.push_back("adaptive");
        else std::printf("(adaptive is not registered: skipped)\n");
        std::vector<Sweep> sweeps;
        for (const std::string& mesher : meshers) {
            Sweep sweep{mesher, {}, nullptr};
            std::printf("%s (hemicube:resolution=128, southwell:tolerance=1e-5)\n", mesher.c_str());
            std::printf("  max_edge  elements   time_s  worst_surface  blocks  probes_L1\n");
            const auto choice = [&](double e) {
                char spec[128];
                std::snprintf(spec, sizeof spec, "%s:max_edge=%.6g", mesher.c_str(), e);
                return chooseKernel<Mesher>(spec, "bench");
            };
            for (double e = start;; e *= 0.8) {
                const auto c = choice(e);
                const double predicted = c.entry->create(c.params)->predictElements(*scene);
                if (predicted > max_elements) {
                    std::printf("  %.4g: %.0f elements predicted, above --max-elements %.0f: stop\n", e, predicted, max_elements);
                    break;
                }
                sweep.steps.push_back(run(scene, reference, mesher, e, threads));
                const Step& s = sweep.steps.back();
                std::printf("  %8.4g  %8zu  %7.2f  %12.2f%%  %5.2f%%  %8.2f%%\n", s.max_edge, s.elements, s.seconds,
                            100 * s.worst, 100 * s.blocks, 100 * s.probes);
                std::fflush(stdout);
                if (s.probes < 0.01) break;
                // A mesher that cannot predict its count (or ignores max_edge) stops on what it built.
                if (double(s.elements) > max_elements || sweep.steps.size() >= 16) {
                    std::printf("  stop: %zu elements built, %zu steps\n", s.elements, sweep.steps.size());
                    break;
                }
            }
            sweeps.push_back(std::move(sweep));
        }
        bool ok = true;
        std::printf("\nto 1%% mean probe error:\n");
        for (Sweep& s : sweeps) {
            for (const Step& step : s.steps)
                if (step.probes < 0.01) { s.reached = &step; break; }
            if (s.reached)
                std::printf("  %-14s %6zu elements, %.2f s (max_edge %.4g)\n", s.mesher.c_str(), s.reached->elements,
                            s.reached->seconds, s.reached->max_edge);
            else if (!s.steps.empty())
                std::printf("  %-14s not reached up to %zu elements (probes %.2f%% there)\n", s.mesher.c_str(),
                            s.steps.back().elements, 100 * s.steps.back().probes);
        }
        // The same comparison at the levels both reach (no target: what the sweep shows on the way).
        for (double level : {0.03, 0.02}) {
            auto first = [&](const Sweep& s) -> const Step* {
                for (const Step& step : s.steps)
                    if (step.probes < level) return &step;
                return nullptr;
            };
            std::printf("to %.0f%%:", 100 * level);
            for (const Sweep& s : sweeps) {
                if (const Step* at = first(s)) std::printf("  %s %zu elements, %.2f s;", s.mesher.c_str(), at->elements, at->seconds);
                else std::printf("  %s not reached;", s.mesher.c_str());
            }
            if (first(sweeps[0]) && first(sweeps[1]))
                std::printf("  discontinuity / uniform elements %.3f", double(first(sweeps[1])->elements) / double(first(sweeps[0])->elements));
            std::printf("\n");
        }
        const Sweep& uniform = sweeps[0];
        const Sweep& disc = sweeps[1];
        if (uniform.reached && disc.reached) {
            const double ratio = double(disc.reached->elements) / double(uniform.reached->elements);
            std::printf("discontinuity / uniform elements at 1%%: %.3f (target <= 0.5): %s\n", ratio, ratio <= 0.5 ? "PASS" : "FAIL");
            ok &= ratio <= 0.5;
        } else {
            std::printf("discontinuity / uniform elements at 1%%: not measurable (%s did not reach 1%% within --max-elements): FAIL\n",
                        disc.reached ? "uniform" : "discontinuity");
            ok = false;
        }
        if (!disc.steps.empty()) {
            const Step& at = disc.reached ? *disc.reached : disc.steps.back();
            std::printf("discontinuity's worst error on the blocks at %zu elements: %.2f%% (target < 1%%): %s\n", at.elements,
                        100 * at.blocks, at.blocks < 0.01 ? "PASS" : "FAIL");
            ok &= at.blocks < 0.01;
        }
        return ok ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_meshing: %s\n", e.what());
        return 2;
    }
}
