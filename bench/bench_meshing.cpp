// bench_meshing: what a mesh that follows the light buys. On the Cornell box, for each mesher,
// max_edge is swept downwards (x 0.8 a step, from --start) until the mean smooth probe error
// (Gouraud display against scenes/cornell_box/reference.json, accuracy/error_measure.h) is below
// 1%; the last step above and the first below are then bisected twice (geometric mean of
// max_edge), so "elements to 1%" is found within about 10% rather than the sweep's 36%. Each step
// is a whole pipeline in this process (mesh, --form-factors, --solver), timed on the wall clock;
// printed: elements, time, worst surface error, the blocks' worst surface error, probe L1.
//
// The form factors default to hemicube:resolution=512 because the benchmark measures meshing:
// the hemicube's own error must sit below the 1% being measured. At resolution 128 it floors
// the probe error near 1.5% whatever the mesh (discontinuity max_edge 0.025, 5,960 elements:
// 1.57% at 128, 1.20% at 512, 1.14% at 1024), so no mesher could show 1%.
//
// discontinuity is swept first. The other meshers then stop at 1%, or at the first mesh with at
// least twice discontinuity's elements (its max_edge chosen from the mesher's prediction to land
// just above that count): a uniform mesh still above 1% there needs more than twice the
// elements, which is the target, without building the 25,000+ elements of a dense F that uniform
// would need to reach 1% itself.
// Targets (issue 12): discontinuity reaches 1% probe error with at most half the elements of
// uniform; discontinuity's worst error on the blocks' sides is below 1% there (or at its finest
// mesh when 1% is not reached). PASS/FAIL is printed; exit status 1 when a target is missed.
//
// Usage: bench_meshing [--start E] [--max-elements N] [--threads T] [--form-factors SPEC] [--solver SPEC]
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
    const Step* reached = nullptr;  // the step with the fewest elements below 1% probe error (into steps)
};

struct Setup {
    std::shared_ptr<Scene> scene;
    const Reference* reference = nullptr;
    std::string form_factors = "hemicube:resolution=512", solver = "southwell:tolerance=1e-5";
    int threads = 0;
};

// `MESHER:max_edge=E` and any further `,key=value` of `extra`.
StageChoice<Mesher> mesherAt(const std::string& mesher, double max_edge, const std::string& extra = "") {
    char spec[160];
    std::snprintf(spec, sizeof spec, "%s:max_edge=%.6g%s", mesher.c_str(), max_edge, extra.c_str());
    return chooseKernel<Mesher>(spec, "bench");
}

Step run(const Setup& setup, const std::string& mesher, double max_edge, const std::string& extra = "") {
    const auto& scene = setup.scene;
    const Reference& reference = *setup.reference;
    const int threads = setup.threads;
    DriverOptions options;
    options.threads = threads;
    const auto start = std::chrono::steady_clock::now();
    Driver driver(scene, options, RunContext{});
    driver.setMesher(mesherAt(mesher, max_edge, extra));
    driver.setFormFactors(chooseKernel<FormFactorKernel>(setup.form_factors, "bench"));
    driver.setSolver(chooseKernel<Solver>(setup.solver, "bench"));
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

double predicted(const Scene& scene, const std::string& mesher, double max_edge) {
    const auto c = mesherAt(mesher, max_edge);
    return c.entry->create(c.params)->predictElements(scene);
}

void print(const Step& s) {
    std::printf("  %8.4g  %8zu  %7.2f  %12.2f%%  %5.2f%%  %8.2f%%\n", s.max_edge, s.elements, s.seconds, 100 * s.worst,
                100 * s.blocks, 100 * s.probes);
    std::fflush(stdout);
}

// Sweeps `mesher` down from `start` until 1% (then bisects the crossing twice), or until a
// built mesh has at least `stop_at` elements (0: no such stop), or the prediction passes
// `max_elements`, or `max_steps` steps. `extra` is appended to each step's spec.
Sweep sweep(const Setup& setup, const std::string& mesher, double start, double max_elements, double stop_at,
            int max_steps = 16, const std::string& extra = "") {
    Sweep out{mesher, {}, nullptr};
    std::printf("%s (%s, %s)\n", mesher.c_str(), setup.form_factors.c_str(), setup.solver.c_str());
    std::printf("  max_edge  elements   time_s  worst_surface  blocks  probes_L1\n");
    for (double e = start;; e *= 0.8) {
        double count = predicted(*setup.scene, mesher, e);
        if (stop_at > 0 && count > stop_at) {
            // Land just above stop_at: the largest max_edge (of 20 bisections in [e, e / 0.8]) that
            // the mesher predicts to give at least stop_at elements.
            double fine = e, coarse = e / 0.8;
            for (int k = 0; k < 20; ++k) {
                const double mid = std::sqrt(fine * coarse);
                (predicted(*setup.scene, mesher, mid) >= stop_at ? fine : coarse) = mid;
            }
            e = fine;
            count = predicted(*setup.scene, mesher, e);
        }
        if (count > max_elements) {
            std::printf("  %.4g: %.0f elements predicted, above --max-elements %.0f: stop\n", e, count, max_elements);
            break;
        }
        out.steps.push_back(run(setup, mesher, e, extra));
        const Step s = out.steps.back();
        print(s);
        if (s.probes < 0.01) break;
        if (stop_at > 0 && double(s.elements) >= stop_at) {
            std::printf("  stop: %zu elements, at least twice discontinuity's, still above 1%%\n", s.elements);
            break;
        }
        // A mesher that cannot predict its count (or ignores max_edge) stops on what it built.
        if (double(s.elements) > max_elements || out.steps.size() >= std::size_t(max_steps)) {
            std::printf("  stop: %zu elements built, %zu steps\n", s.elements, out.steps.size());
            break;
        }
    }
    // Bisect the crossing: the last step above 1% and the first below.
    if (out.steps.size() >= 2 && out.steps.back().probes < 0.01 && stop_at == 0) {
        double above = out.steps[out.steps.size() - 2].max_edge, below = out.steps.back().max_edge;
        for (int k = 0; k < 2; ++k) {
            const double mid = std::sqrt(above * below);
            out.steps.push_back(run(setup, mesher, mid, extra));
            print(out.steps.back());
            (out.steps.back().probes < 0.01 ? below : above) = mid;
        }
    }
    for (const Step& step : out.steps)  // the fewest elements below 1%
        if (step.probes < 0.01 && (!out.reached || step.elements < out.reached->elements)) out.reached = &step;
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    double start = 0.1;
    double max_elements = 25000;
    Setup setup;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--start")) start = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--max-elements")) max_elements = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--threads")) setup.threads = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--form-factors")) setup.form_factors = argv[i + 1];
        else if (!std::strcmp(argv[i], "--solver")) setup.solver = argv[i + 1];
        else {
            std::fprintf(stderr, "bench_meshing: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    try {
        setup.scene = std::make_shared<Scene>(loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json"));
        const Reference reference = readReference(defaultReferencePath(*setup.scene));
        setup.reference = &reference;
        chooseKernel<FormFactorKernel>(setup.form_factors, "--form-factors");  // a bad spec fails before any run
        chooseKernel<Solver>(setup.solver, "--solver");
        std::vector<Sweep> sweeps;
        sweeps.reserve(3);  // disc and uniform below refer into it
        sweeps.push_back(sweep(setup, "discontinuity", start, max_elements, 0));
        const Sweep& disc = sweeps[0];
        const double twice = disc.reached ? 2.0 * double(disc.reached->elements) : 0.0;
        sweeps.push_back(sweep(setup, "uniform", start, max_elements, twice));
        // adaptive (no target; its estimate does not see the contact shadows, so its probe error
        // stays near 4.5%): four starting meshes, each refined to at most twice discontinuity's count.
        char cap[64] = "";
        if (twice > 0) std::snprintf(cap, sizeof cap, ",max_elements=%.0f", twice);
        if (registry<Mesher>().find("adaptive")) sweeps.push_back(sweep(setup, "adaptive", start, max_elements, twice, 4, cap));
        else std::printf("(adaptive is not registered: skipped)\n");
        const Sweep& uniform = sweeps[1];

        bool ok = true;
        std::printf("\nto 1%% mean probe error:\n");
        for (const Sweep& s : sweeps) {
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
            std::printf("to %.0f%% (first step of the sweep below it):", 100 * level);
            for (const Sweep& s : sweeps) {
                if (const Step* at = first(s)) std::printf("  %s %zu elements, %.2f s;", s.mesher.c_str(), at->elements, at->seconds);
                else std::printf("  %s not reached;", s.mesher.c_str());
            }
            if (first(uniform) && first(disc))
                std::printf("  discontinuity / uniform elements %.3f", double(first(disc)->elements) / double(first(uniform)->elements));
            std::printf("\n");
        }
        if (disc.reached && uniform.reached) {
            const double ratio = double(disc.reached->elements) / double(uniform.reached->elements);
            std::printf("discontinuity / uniform elements at 1%%: %.3f (target <= 0.5): %s\n", ratio, ratio <= 0.5 ? "PASS" : "FAIL");
            ok &= ratio <= 0.5;
        } else if (disc.reached && !uniform.steps.empty() && double(uniform.steps.back().elements) >= twice) {
            const Step& last = uniform.steps.back();
            std::printf("discontinuity / uniform elements at 1%%: below %.3f (uniform still at %.2f%% with %zu elements, "
                        "%.2fx discontinuity's %zu; target <= 0.5): PASS\n",
                        double(disc.reached->elements) / double(last.elements), 100 * last.probes, last.elements,
                        double(last.elements) / double(disc.reached->elements), disc.reached->elements);
        } else {
            std::printf("discontinuity / uniform elements at 1%%: not measurable (%s): FAIL\n",
                        disc.reached ? "uniform stopped below twice discontinuity's elements (--max-elements)"
                                     : "discontinuity did not reach 1% within --max-elements");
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
