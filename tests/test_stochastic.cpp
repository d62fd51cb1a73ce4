// The stochastic solvers (stochastic_jacobi, stochastic_shooting, stochastic_southwell):
// their estimates against exact values within their own standard errors, the standard errors
// against the spread over seeds, the 1/sqrt(rays) law, determinism over seeds and threads,
// cancellation, and the Cornell box against its path-traced reference.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include <unistd.h>

#include "accuracy/error_measure.h"
#include "accuracy/reference.h"
#include "io/output.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"
#include "solvers/solver_support.h"

namespace rad {
namespace {

const Scene& furnace() {
    static const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/furnace_cube/furnace_cube.json");
    return scene;
}

// Each solver with a budget of about 10^5..10^6 rays on the 96-element furnace, run to (near)
// its expected value: shooting to a residual far below the noise, Jacobi for a fixed number of
// averaged iterations, Southwell for a fixed number of shots. `rays` scales the budget.
std::string spec(const std::string& solver, long rays, std::uint64_t seed = 0) {
    const std::string s = seed ? ",seed=" + std::to_string(seed) : "";
    if (solver == "stochastic_jacobi")
        return "stochastic_jacobi:rays=" + std::to_string(rays) + ",burn_in=1e-4,tolerance=0,max_iterations=24" + s;
    if (solver == "stochastic_shooting")
        return "stochastic_shooting:rays=" + std::to_string(rays) + ",tolerance=1e-7" + s;
    // 1400 shots bring the unshot power to about 1e-4 of the emitted (96 elements, rho = 0.5).
    return "stochastic_southwell:rays=" + std::to_string(rays / 100) + ",tolerance=0,max_iterations=1400" + s;
}

struct Result {
    std::vector<Rgb> radiosity, standard_error;
    SolveSummary summary;
};

Result solve(const Scene& scene, const std::string& mesher, const std::string& solver, DriverOptions options = {}) {
    options.snapshot_every = 1 << 20;
    auto driver = test::makeDriver(scene, mesher, "exact", solver, options);
    Result run;
    run.summary = driver->solve();
    run.radiosity = driver->latest()->radiosity;
    run.standard_error = driver->latest()->standard_error;
    return run;
}

class EveryStochasticSolver : public ::testing::TestWithParam<std::string> {};

// scenes/furnace_cube: B = E / (1 - rho) = 2 exactly, on every element of any mesh. Each element
// within 4 of its own standard errors (96 elements: P(any |z| > 4) ~ 0.6% for an honest
// estimate), plus the bias the iteration leaves (below 1e-4 of B by the settings above).
TEST_P(EveryStochasticSolver, FurnaceWithinFourStandardErrors) {
    const Result run = solve(furnace(), "uniform:max_edge=0.25", spec(GetParam(), 100000));
    ASSERT_EQ(run.radiosity.size(), 96u);
    ASSERT_EQ(run.standard_error.size(), 96u);
    double mean_relative_se = 0.0;
    for (std::size_t i = 0; i < run.radiosity.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            const double se = run.standard_error[i][c];
            ASSERT_GT(se, 0.0) << "element " << i;
            EXPECT_NEAR(run.radiosity[i][c], 2.0, 4.0 * se + 2e-4 * 2.0) << GetParam() << " element " << i;
        }
        mean_relative_se += run.standard_error[i].r / 2.0 / double(run.radiosity.size());
    }
    // And the test has teeth: the standard errors are a few percent, not huge.
    EXPECT_LT(mean_relative_se, 0.05) << GetParam();
    EXPECT_GT(mean_relative_se, 1e-4) << GetParam();
}

// The reported standard errors against the actual spread: over 8 seeds, z = (B - 2) / SE has
// E z^2 = 1 when the estimate is honest; a spread that falls as 1/sqrt(rays): 4x the rays,
// half the spread.
TEST_P(EveryStochasticSolver, StandardErrorsMatchTheSpreadWhichFallsAsOneOverSqrtRays) {
    constexpr int kSeeds = 8;
    double spread[2] = {0.0, 0.0};
    for (int budget = 0; budget < 2; ++budget) {
        const long rays = budget == 0 ? 20000 : 80000;
        std::vector<Result> runs;
        for (int s = 0; s < kSeeds; ++s)
            runs.push_back(solve(furnace(), "uniform:max_edge=0.25", spec(GetParam(), rays, 1000 + std::uint64_t(s))));
        const std::size_t n = runs[0].radiosity.size();
        double z2 = 0.0, variance = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            double mean = 0.0;
            for (const Result& r : runs) mean += r.radiosity[i].g / kSeeds;
            for (const Result& r : runs) {
                variance += (r.radiosity[i].g - mean) * (r.radiosity[i].g - mean) / (kSeeds - 1) / double(n);
                const double z = (r.radiosity[i].g - 2.0) / r.standard_error[i].g;
                z2 += z * z / double(kSeeds * n);
            }
        }
        spread[budget] = std::sqrt(variance);
        std::printf("%s, %ld rays: spread %.3g, mean z^2 %.3f\n", GetParam().c_str(), rays, spread[budget], z2);
        // 768 z values: the mean of z^2 is within about 0.1 of 1 by chance.
        EXPECT_NEAR(z2, 1.0, 0.35) << GetParam() << " at " << rays << " rays";
    }
    EXPECT_NEAR(spread[1] / spread[0], 0.5, 0.15) << GetParam();
}

// Same seed: the same bits, on 1 and 2 threads; another seed: other numbers. A scene with
// occluders, colours and an open side (rays that escape): the Cornell box, coarse.
TEST_P(EveryStochasticSolver, SameSeedSameBitsOnAnyThreadCount) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const std::string solver = GetParam() + ":rays=20000,max_iterations=12,tolerance=0";
    Result runs[3];
    for (int t = 0; t < 3; ++t) {
        DriverOptions options;
        options.threads = t == 0 ? 1 : 2;
        options.seed = t == 2 ? 8 : 7;
        runs[t] = solve(scene, "uniform:max_edge=0.2", solver, options);
    }
    const std::size_t n = runs[0].radiosity.size();
    ASSERT_GT(n, 50u);
    ASSERT_EQ(runs[1].radiosity.size(), n);
    EXPECT_EQ(std::memcmp(runs[0].radiosity.data(), runs[1].radiosity.data(), n * sizeof(Rgb)), 0);
    EXPECT_EQ(std::memcmp(runs[0].standard_error.data(), runs[1].standard_error.data(), n * sizeof(Rgb)), 0);
    EXPECT_NE(std::memcmp(runs[0].radiosity.data(), runs[2].radiosity.data(), n * sizeof(Rgb)), 0);
    // The `seed` parameter overrides the run's seed.
    DriverOptions other;
    other.seed = 99;
    const Result fixed_a = solve(scene, "uniform:max_edge=0.2", solver + ",seed=7");
    const Result fixed_b = solve(scene, "uniform:max_edge=0.2", solver + ",seed=7", other);
    EXPECT_EQ(std::memcmp(fixed_a.radiosity.data(), fixed_b.radiosity.data(), n * sizeof(Rgb)), 0);
}

// A cancel from another thread stops a long run inside its rays, as rad::Cancelled.
TEST_P(EveryStochasticSolver, CancelMidRunThrowsCancelled) {
    auto driver = test::makeDriver(furnace(), "uniform:max_edge=0.1",
                                   "exact", GetParam() + ":rays=30000000,tolerance=0,max_iterations=1000000");
    std::atomic<bool> done{false};
    std::thread canceller([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        driver->context().cancel.cancel();
        done = true;
    });
    const auto start = std::chrono::steady_clock::now();
    EXPECT_THROW(driver->solve(), Cancelled);
    canceller.join();
    EXPECT_TRUE(done.load());
    // 3 10^7 rays a step take seconds; the cancel is seen within a block of rays.
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
}

// A step of a solver whose run is cancelled throws from inside the ray loop (no driver check).
TEST_P(EveryStochasticSolver, StepThrowsCancelledInsideItsRays) {
    const Scene& scene = furnace();
    auto driver = test::makeDriver(scene, "uniform:max_edge=0.25", "exact", "direct");
    RunContext context;
    RadiositySystem system{driver->mesh()};
    system.context = &context;
    const auto choice = chooseKernel<Solver>(GetParam(), "test");
    auto solver = choice.entry->create(choice.params);
    SolverState state;
    solver->init(system, state);
    context.cancel.cancel();
    EXPECT_THROW(solver->step(system, state), Cancelled);
}

INSTANTIATE_TEST_SUITE_P(Registered, EveryStochasticSolver,
                         ::testing::Values("stochastic_jacobi", "stochastic_shooting", "stochastic_southwell"));

TEST(StochasticSolvers, AreRegisteredAsStochasticWithoutFormFactors) {
    for (const char* name : {"stochastic_jacobi", "stochastic_shooting", "stochastic_southwell"}) {
        const auto* entry = registry<Solver>().find(name);
        ASSERT_NE(entry, nullptr) << name;
        EXPECT_EQ(entry->traits.form_factors, FormFactorAccess::None) << name;
        EXPECT_EQ(entry->traits.error_model, ErrorModel::Stochastic) << name;
    }
}

// elements.csv and solution.vtp carry the standard error when the solution has one.
TEST(StochasticSolvers, OutputsCarryTheStandardError) {
    auto driver = test::makeDriver(furnace(), "none", "exact", "stochastic_shooting:rays=5000");
    driver->solve();
    const auto snapshot = driver->latest();
    ASSERT_EQ(snapshot->standard_error.size(), 6u);
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("rad_stochastic_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    writeElementsCsv(dir / "elements.csv", driver->mesh(), snapshot->radiosity, snapshot->standard_error);
    writeVtp(dir / "solution.vtp", driver->mesh(), *snapshot);
    const auto rows = readCsvRows(dir / "elements.csv");
    ASSERT_EQ(rows.size(), 6u);
    for (std::size_t i = 0; i < rows.size(); ++i)
        EXPECT_DOUBLE_EQ(std::stod(rows[i].at("standard_error_g")), snapshot->standard_error[i].g);
    std::ifstream vtp(dir / "solution.vtp");
    const std::string text((std::istreambuf_iterator<char>(vtp)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("Name=\"standard_error\""), std::string::npos);
    // Without one (a deterministic solver), no such column.
    writeElementsCsv(dir / "plain.csv", driver->mesh(), snapshot->radiosity);
    EXPECT_EQ(readCsvRows(dir / "plain.csv").front().count("standard_error_r"), 0u);
    std::filesystem::remove_all(dir);
}

// The Cornell box (uniform mesh, max_edge 0.1) against scenes/cornell_box/reference.json.
// Each surface mean of stochastic Jacobi lies within 4 of its combined standard error (the
// solver's, sqrt(sum A_i^2 SE_i^2) / A_S, and the reference's) plus the mesh's own
// discretisation error, taken from a converged deterministic solution of the same mesh with
// hemicube-512 form factors (their point-to-area error included: 1% margin). The worst and mean
// errors below the figures measured with margin (worst 2.45%, mean 0.99% at the defaults;
// hemicube-512 + southwell on this mesh: 3.6%, 1.35%): at this mesh the error is mostly the
// mesh's, not the noise's.
TEST(StochasticSolvers, CornellBoxAgainstTheReference) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const Reference reference = readReference(defaultReferencePath(scene));
    ASSERT_EQ(reference.scene_hash, hashScene(scene)) << "scenes/cornell_box/reference.json is stale";
    DriverOptions options;
    options.snapshot_every = 1 << 20;
    auto stochastic = test::makeDriver(scene, "uniform:max_edge=0.1", "exact", "stochastic_jacobi", options);
    stochastic->solve();
    const Mesh& mesh = stochastic->mesh();
    const auto& B = stochastic->latest()->radiosity;
    const auto& se = stochastic->latest()->standard_error;
    auto deterministic = test::makeDriver(scene, "uniform:max_edge=0.1", "hemicube:resolution=512",
                                          "southwell:tolerance=1e-7", options);
    deterministic->solve();
    const ErrorReport report = measureError(mesh, B, reference);
    const ErrorReport floor = measureError(deterministic->mesh(), deterministic->latest()->radiosity, reference);
    std::printf("stochastic_jacobi: worst %.2f%% (%s), mean %.3f%%; hemicube-512 + southwell: worst %.2f%%, mean %.3f%%\n",
                100 * report.surface_max, report.worst_surface.c_str(), 100 * report.surface_mean,
                100 * floor.surface_max, 100 * floor.surface_mean);
    const std::size_t surfaces = mesh.surfaces.size();
    std::vector<double> area(surfaces, 0.0);
    std::vector<Rgb> mean(surfaces, Rgb(0.0)), variance(surfaces, Rgb(0.0));
    for (std::size_t i = 0; i < mesh.size(); ++i) area[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const std::size_t s = std::size_t(mesh.elements[i].surface);
        const double w = mesh.elements[i].area / area[s];
        mean[s] += w * B[i];
        variance[s] += w * w * se[i] * se[i];
    }
    for (std::size_t s = 0; s < surfaces; ++s) {
        const ReferenceSurface& r = reference.surfaces[s];
        for (int c = 0; c < 3; ++c) {
            if (r.mean[c] <= 0.0) continue;
            const double noise = std::sqrt(variance[s][c] + r.standard_error[c] * r.standard_error[c]);
            const double discretisation = (floor.surfaces[s].relative_error[c] + 0.01) * r.mean[c];
            EXPECT_NEAR(mean[s][c], r.mean[c], 4.0 * noise + discretisation) << r.name << " channel " << c;
        }
    }
    EXPECT_LT(report.surface_max, 0.04);
    EXPECT_LT(report.surface_mean, 0.015);
}

}  // namespace
}  // namespace rad
