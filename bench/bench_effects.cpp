// bench_effects: what each shortcut of the scene analysis saves (issue 6). For each, a
// scene that triggers it is solved twice in the same run, with --effects auto and with
// --effects all (RunContext::full_computation), and the gain is the ratio of the two
// wall times (best of 3). Each gain must be above 1; the results are compared too.
//
//   visibility       convex room, montecarlo pairs: shadow rays skipped vs traced
//   color            grey room, direct: one LU for three channels vs three; jacobi: one
//                    channel gathered and copied vs three (solve stage only)
//   interreflection  rho = 0 room: B = E at once vs form factors + solve
//   emitters         dark room: B = 0 at once vs form factors + solve
//   rho = 0 rows     room with black surfaces, gauss_seidel: their rows never computed
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/driver.h"
#include "../tests/scene_builders.h"

using namespace rad;

namespace {

struct Timing {
    double seconds = 1e300;
    std::vector<Rgb> radiosity;
};

// Best of 3 wall times of the whole pipeline, or (solve_only) of the solve stage alone.
Timing solve(const Scene& scene, const std::string& mesher, const std::string& ff, const std::string& solver,
             bool full, bool solve_only) {
    Timing best;
    for (int repeat = 0; repeat < 3; ++repeat) {
        RunContext context;
        context.full_computation = full;
        Driver driver(std::make_shared<Scene>(scene), DriverOptions{}, context);
        driver.setMesher(chooseKernel<Mesher>(mesher, "bench"));
        driver.setFormFactors(chooseKernel<FormFactorKernel>(ff, "bench"));
        driver.setSolver(chooseKernel<Solver>(solver, "bench"));
        const auto start = std::chrono::steady_clock::now();
        driver.solve();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double seconds = solve_only ? driver.times().solve_s : wall;
        if (seconds < best.seconds) best = {seconds, driver.latest()->radiosity};
    }
    return best;
}

double largestDifference(const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
    double worst = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i)
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(a[i][c] - b[i][c]) / std::max(std::abs(b[i][c]), 1e-300));
    return worst;
}

}  // namespace

int main() {
    struct Case {
        const char* effect;
        Scene scene;
        const char *mesher, *form_factors, *solver;
        bool solve_only;  // the shortcut changes only the solve stage
    };
    Scene coloured_black = test::boxRoom(0.5, 1.0, 0.0, Vec3(1.0, 1.0, 1.0));
    coloured_black.surfaces[2].reflectance = Rgb(0.6, 0.2, 0.1);  // coloured, so only the rho = 0 shortcut applies
    coloured_black.surfaces[0].reflectance = Rgb(0.0);
    coloured_black.surfaces[3].reflectance = Rgb(0.0);
    coloured_black.surfaces[5].reflectance = Rgb(0.0);
    const Case cases[] = {
        {"visibility", test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.2", "montecarlo:strategy=pairs,samples=64",
         "gauss_seidel:tolerance=1e-6", false},
        {"color", test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.08", "exact", "direct", true},
        {"color (gather)", test::boxRoom(0.9, 1.0, 0.0), "uniform:max_edge=0.08", "exact", "jacobi:tolerance=1e-9", true},
        {"interreflection", test::boxRoom(0.0, 1.0, 0.0), "uniform:max_edge=0.1", "exact", "gauss_seidel", false},
        {"emitters", test::boxRoom(0.5, 0.0, 0.0), "uniform:max_edge=0.1", "exact", "gauss_seidel", false},
        {"rho = 0 rows", coloured_black, "uniform:max_edge=0.1", "exact", "gauss_seidel:tolerance=1e-8", false},
    };
    std::printf("gain of each shortcut: --effects all time / --effects auto time (best of 3, same run)\n");
    std::printf("%-16s %10s %10s %8s %14s\n", "shortcut", "auto s", "all s", "gain", "max rel diff");
    bool all_above_one = true;
    for (const Case& c : cases) {
        const Timing fast = solve(c.scene, c.mesher, c.form_factors, c.solver, false, c.solve_only);
        const Timing full = solve(c.scene, c.mesher, c.form_factors, c.solver, true, c.solve_only);
        const double gain = full.seconds / fast.seconds;
        all_above_one &= gain > 1.0;
        std::printf("%-16s %10.4f %10.4f %8.2f %14.3g %s\n", c.effect, fast.seconds, full.seconds, gain,
                    largestDifference(fast.radiosity, full.radiosity), gain > 1.0 ? "PASS" : "FAIL");
    }
    return all_above_one ? 0 : 1;
}
