// Conformance of every registered solver on analytic scenes: the furnace (B = E / (1 - rho)
// for any mesh), the cube room of REFERENCE.md, agreement with the direct solver, and the
// energy identity of closed scenes with uniform reflectance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "scene_builders.h"
#include "solvers/solver_support.h"

namespace rad {
namespace {

// The error of B is at most |r| / (1 - rho_max); the residual is relative to sum A E,
// i.e. relative to B's own scale here. Tolerance for an error of `error` at reflectance rho:
double toleranceFor(double error, double rho) { return error * (1.0 - rho) * 0.5; }

class EverySolver : public ::testing::TestWithParam<std::string> {};

// Methods whose solution lives on elements of their own (hierarchical: the leaves of its
// quadtrees, SolverState::mesh) approximate F themselves: they are held to the surfaces'
// area-weighted means, within the tolerance's bound plus what a 1% error of their form factors'
// row sums does to B.
bool ownElements(Driver& driver) {
    const auto latest = driver.latest();
    return latest && latest->mesh && latest->mesh.get() != &driver.mesh();
}
std::vector<Rgb> surfaceMeans(const Mesh& mesh, const std::vector<Rgb>& radiosity) {
    std::vector<Rgb> sum(mesh.surfaces.size(), Rgb(0.0));
    std::vector<double> area(mesh.surfaces.size(), 0.0);
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        sum[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area * radiosity[i];
        area[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area;
    }
    for (std::size_t s = 0; s < sum.size(); ++s)
        if (area[s] > 0.0) sum[s] /= area[s];
    return sum;
}
// Row sums off by delta = 1%: B = E / (1 - rho (1 + delta)) against E / (1 - rho), a relative error
// of rho delta / (1 - rho (1 + delta)) (vacuous as rho (1 + delta) reaches 1: the furnace at 0.99).
double ownFormFactorAllowance(double rho) {
    const double delta = 0.01;
    return rho * (1.0 + delta) < 1.0 ? rho * delta / (1.0 - rho * (1.0 + delta)) : INFINITY;
}
// Every surface mean of the driver's solution within `relative` of expected[surface].
void expectSurfaceMeans(Driver& driver, const std::vector<Rgb>& expected, double relative, const std::string& what) {
    const auto latest = driver.latest();
    const std::vector<Rgb> got = surfaceMeans(*latest->mesh, latest->radiosity);
    ASSERT_EQ(got.size(), expected.size()) << what;
    for (std::size_t s = 0; s < got.size(); ++s)
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(got[s][c], expected[s][c], relative * std::abs(expected[s][c]) + 1e-12)
                << what << " surface " << latest->mesh->surfaces[s].name << " channel " << c;
}

// Stochastic solvers (ErrorModel::Stochastic) estimate B with a standard error per element
// instead of converging to a tolerance: they are run with enough rays to be quick, and every
// element must lie within 5 of its own standard errors of the exact value, plus the bias the
// iteration leaves: the power still unshot at the end (relative r: the shooting solvers'
// residual, stochastic_jacobi's burn_in if larger) moves B_i by at most r sum A E / ((1 - rho_max) A_i).
bool isStochastic(const std::string& spec) {
    return chooseKernel<Solver>(spec, "test").entry->traits.error_model == ErrorModel::Stochastic;
}

// A stochastic solver's settings for a scene of reflectance up to rho.
std::string stochasticSpec(const std::string& spec, double rho) {
    const std::string name = chooseKernel<Solver>(spec, "test").entry->name;
    if (name == "stochastic_jacobi") {
        // The incremental start reaches burn_in after log(burn_in) / log(rho) steps (closed
        // grey rooms), then 20 averaged regular iterations.
        const long start = long(std::ceil(std::log(1e-3) / std::log(rho))) + 1;
        return name + ":rays=20000,burn_in=1e-3,tolerance=0,max_iterations=" + std::to_string(start + 20);
    }
    if (name == "stochastic_southwell") return name + ":rays=100,tolerance=1e-2,max_iterations=10000000";
    return name + ":rays=20000,tolerance=1e-4,max_iterations=10000000";
}

double stochasticBias(Driver& driver, const SolveSummary& summary, double rho_max, std::size_t i) {
    const Params& params = driver.solver().params;
    const double r = std::max(params.values().count("burn_in") ? params.real("burn_in") : 0.0, summary.residual);
    double emitted = 0.0;
    for (const Element& e : driver.mesh().elements) emitted += e.area * std::max({e.emission.r, e.emission.g, e.emission.b});
    return 1.01 * r * emitted / ((1.0 - rho_max) * driver.mesh().elements[i].area);
}

// Every B_i within 5 standard errors plus the bias bound of `expected(i)`.
template <class Expected>
void expectWithinStandardErrors(Driver& driver, const SolveSummary& summary, double rho_max, Expected expected,
                                const std::string& what) {
    const auto& b = driver.latest()->radiosity;
    const auto& se = driver.latest()->standard_error;
    ASSERT_EQ(se.size(), b.size()) << what << ": no standard error";
    for (std::size_t i = 0; i < b.size(); ++i) {
        const double bias = stochasticBias(driver, summary, rho_max, i);
        for (int c = 0; c < 3; ++c) {
            ASSERT_NEAR(b[i][c], expected(i)[c], 5.0 * se[i][c] + bias) << what << " element " << i << " channel " << c;
        }
    }
}

TEST_P(EverySolver, FurnaceGivesEOverOneMinusRho) {
    for (double rho : {0.5, 0.9, 0.99}) {
        const Scene scene = test::boxRoom(rho, 1.0, 1.0);
        std::string spec = GetParam();
        if (isStochastic(spec)) {
            for (const char* mesher : {"none", "uniform:max_edge=0.25"}) {
                auto driver = test::makeDriver(scene, mesher, "exact", stochasticSpec(spec, rho));
                const SolveSummary summary = driver->solve();
                expectWithinStandardErrors(*driver, summary, rho, [&](std::size_t) { return Rgb(1.0 / (1.0 - rho)); },
                                           spec + " rho=" + test::num(rho) + " " + mesher);
            }
            continue;
        }
        // Set the tolerance from the error bound: 1e-6 relative needs tol ~ 1e-6 (1 - rho).
        const auto choice = chooseKernel<Solver>(spec, "test");
        if (choice.params.values().count("tolerance")) {
            const std::string tol = test::num(toleranceFor(1e-6, rho));
            spec = choice.entry->name + ":tolerance=" + tol + ",max_iterations=10000000";
            if (choice.params.values().count("step")) spec += ",step=" + choice.params.word("step");
        }
        for (const char* mesher : {"none", "uniform:max_edge=0.25"}) {
            auto driver = test::makeDriver(scene, mesher, "exact", spec);
            const SolveSummary summary = driver->solve();
            ASSERT_TRUE(summary.converged) << spec << " rho=" << rho;
            const double expected = 1.0 / (1.0 - rho);
            if (ownElements(*driver)) {
                expectSurfaceMeans(*driver, std::vector<Rgb>(6, Rgb(expected)), 1e-6 + ownFormFactorAllowance(rho),
                                   spec + " rho=" + test::num(rho) + " " + mesher);
                continue;
            }
            for (const Rgb& b : driver->latest()->radiosity)
                for (int c = 0; c < 3; ++c) ASSERT_NEAR(b[c], expected, 1e-6 * expected) << spec << " rho=" << rho << " " << mesher;
        }
    }
}

TEST_P(EverySolver, CubeRoomMatchesReference) {
    struct Case { double rho, floor, ceiling, wall; };
    for (const Case& c : {Case{0.5, 1.0909090981, 0.1817458261, 0.1818362689},
                          Case{0.9, 2.3728813748, 1.5253105511, 1.5254520185}}) {
        auto choice = chooseKernel<Solver>(GetParam(), "test");
        std::string spec = GetParam();
        if (isStochastic(spec)) {
            auto driver = test::makeDriver(test::boxRoom(c.rho, 1.0, 0.0), "none", "exact", stochasticSpec(spec, c.rho));
            const SolveSummary summary = driver->solve();
            const double wall[] = {c.floor, c.ceiling, c.wall, c.wall, c.wall, c.wall};
            expectWithinStandardErrors(*driver, summary, c.rho, [&](std::size_t i) { return Rgb(wall[i]); }, spec);
            continue;
        }
        if (choice.params.values().count("tolerance")) {
            spec = choice.entry->name + ":tolerance=1e-11,max_iterations=10000000";
            if (choice.params.values().count("step")) spec += ",step=" + choice.params.word("step");
        }
        auto driver = test::makeDriver(test::boxRoom(c.rho, 1.0, 0.0), "none", "exact", spec);
        ASSERT_TRUE(driver->solve().converged);
        if (ownElements(*driver)) {
            // Its own elements are not one per face: the one-patch values do not apply; a fine
            // direct solution (400 elements per face ... 0.05) is the continuous one to 0.2%.
            auto fine = test::makeDriver(test::boxRoom(c.rho, 1.0, 0.0), "uniform:max_edge=0.1", "exact", "direct");
            fine->solve();
            expectSurfaceMeans(*driver, surfaceMeans(fine->mesh(), fine->latest()->radiosity),
                               0.002 + ownFormFactorAllowance(c.rho), spec);
            continue;
        }
        const auto& b = driver->latest()->radiosity;
        EXPECT_NEAR(b[0].r, c.floor, 2e-8) << spec;
        EXPECT_NEAR(b[1].g, c.ceiling, 2e-8) << spec;
        for (int w = 2; w < 6; ++w) EXPECT_NEAR(b[std::size_t(w)].b, c.wall, 2e-8) << spec;
    }
}

TEST_P(EverySolver, AgreesWithDirectWithinTheResidualBound) {
    // An uneven room: 2 x 1 x 1.5, meshed, coloured reflectance per surface, one emitter.
    Scene scene = test::boxRoom(0.5, 0.0, 0.0, Vec3(2.0, 1.0, 1.5));
    scene.surfaces[1].emitted_radiosity = Rgb(3.0, 2.0, 1.0);
    scene.surfaces[2].reflectance = Rgb(0.8, 0.1, 0.1);
    scene.surfaces[3].reflectance = Rgb(0.1, 0.7, 0.1);
    const double tolerance = 1e-9;
    std::string spec = GetParam();
    auto choice = chooseKernel<Solver>(spec, "test");
    if (choice.params.values().count("tolerance")) {
        spec = choice.entry->name + ":tolerance=1e-9,max_iterations=10000000";
        if (choice.params.values().count("step")) spec += ",step=" + choice.params.word("step");
    }
    auto reference = test::makeDriver(scene, "uniform:max_edge=0.5", "exact", "direct");
    reference->solve();
    if (isStochastic(spec)) {
        // rho_max 0.8 (the red wall's red channel).
        auto driver = test::makeDriver(scene, "uniform:max_edge=0.5", "exact", stochasticSpec(spec, 0.8));
        const SolveSummary summary = driver->solve();
        const auto& expected = reference->latest()->radiosity;
        expectWithinStandardErrors(*driver, summary, 0.8, [&](std::size_t i) { return expected[i]; }, spec);
        return;
    }
    auto driver = test::makeDriver(scene, "uniform:max_edge=0.5", "exact", spec);
    ASSERT_TRUE(driver->solve().converged);
    if (ownElements(*driver)) {
        // Against a direct solution on a mesh as fine as its leaves, by surface means.
        auto fine = test::makeDriver(scene, "uniform:max_edge=0.1", "exact", "direct");
        fine->solve();
        expectSurfaceMeans(*driver, surfaceMeans(fine->mesh(), fine->latest()->radiosity),
                           0.002 + tolerance / (1.0 - 0.8) + ownFormFactorAllowance(0.8), spec);
        return;
    }
    const auto& expected = reference->latest()->radiosity;
    const auto& got = driver->latest()->radiosity;
    // |error| <= |r| / (1 - rho_max), in the area-weighted L1 norm relative to sum A E.
    RadiositySystem system{reference->mesh(), &reference->formFactors()};
    std::vector<Rgb> difference(got.size());
    for (std::size_t i = 0; i < got.size(); ++i) difference[i] = got[i] - expected[i];
    EXPECT_LE(relativeNorm(system, difference), tolerance / (1.0 - 0.8) * 1.01) << spec;
}

TEST_P(EverySolver, ClosedRoomEnergyIdentity) {
    // sum A_i B_i = sum A_i E_i / (1 - rho) for a closed scene with uniform rho.
    Scene scene = test::boxRoom(0.7, 0.0, 0.0, Vec3(1.0, 2.0, 3.0));
    scene.surfaces[4].emitted_radiosity = Rgb(1.0, 0.5, 0.25);
    auto choice = chooseKernel<Solver>(GetParam(), "test");
    std::string spec = GetParam();
    if (isStochastic(spec)) {
        // The total power within 5 of its standard error sqrt(sum A_i^2 SE_i^2) (an upper
        // bound: the hits of one ray set are negatively correlated) plus the unshot bias.
        auto driver = test::makeDriver(scene, "uniform:max_edge=0.6", "exact", stochasticSpec(spec, 0.7));
        const SolveSummary summary = driver->solve();
        const auto& mesh = driver->mesh();
        const auto& se = driver->latest()->standard_error;
        ASSERT_EQ(se.size(), mesh.size()) << spec;
        RadiositySystem system{mesh};
        std::vector<Rgb> emission;
        for (const Element& e : mesh.elements) emission.push_back(e.emission);
        const double emitted = power(system, emission);
        double variance = 0.0;
        for (std::size_t i = 0; i < mesh.size(); ++i)
            for (int c = 0; c < 3; ++c) variance += std::pow(mesh.elements[i].area * se[i][c], 2);
        const double bias = stochasticBias(*driver, summary, 0.7, 0) * mesh.elements[0].area * 3.0;
        EXPECT_NEAR(power(system, driver->latest()->radiosity), emitted / (1.0 - 0.7), 5.0 * std::sqrt(variance) + bias)
            << spec;
        return;
    }
    if (choice.params.values().count("tolerance")) {
        spec = choice.entry->name + ":tolerance=1e-10,max_iterations=10000000";
        if (choice.params.values().count("step")) spec += ",step=" + choice.params.word("step");
    }
    auto driver = test::makeDriver(scene, "uniform:max_edge=0.6", "exact", spec);
    ASSERT_TRUE(driver->solve().converged);
    if (ownElements(*driver)) {
        const Mesh& leaves = *driver->latest()->mesh;
        RadiositySystem system{leaves};
        std::vector<Rgb> emission;
        for (const Element& e : leaves.elements) emission.push_back(e.emission);
        const double emitted = power(system, emission);
        EXPECT_NEAR(power(system, driver->latest()->radiosity), emitted / (1.0 - 0.7),
                    (1e-7 + ownFormFactorAllowance(0.7)) * emitted / 0.3)
            << spec;
        return;
    }
    RadiositySystem system{driver->mesh(), &driver->formFactors()};
    std::vector<Rgb> emission;
    for (const Element& e : driver->mesh().elements) emission.push_back(e.emission);
    const double emitted = power(system, emission);
    EXPECT_NEAR(power(system, driver->latest()->radiosity), emitted / (1.0 - 0.7), 1e-7 * emitted / 0.3) << spec;
}

// No solver creates energy silently: in the closed furnace at rho 0.9, sum A B may exceed
// sum A E / (1 - rho) by no more than the solver's stated error (deterministic: the residual's
// bound r sum A E / (1 - rho); stochastic: 5 standard errors of the total power plus the unshot
// bias, as in ClosedRoomEnergyIdentity), unless the solve warned about it.
TEST_P(EverySolver, CreatesNoEnergyUnlessItWarns) {
    const double rho = 0.9;
    std::string spec = GetParam();
    const auto choice = chooseKernel<Solver>(spec, "test");
    if (isStochastic(spec)) {
        spec = stochasticSpec(spec, rho);
    } else if (choice.params.values().count("tolerance")) {
        spec = choice.entry->name + ":tolerance=1e-8,max_iterations=10000000";
        if (choice.params.values().count("step")) spec += ",step=" + choice.params.word("step");
    }
    std::mutex mutex;
    std::vector<std::string> warnings;
    RunContext context;
    context.warn = [&](const std::string& message) {
        std::lock_guard<std::mutex> lock(mutex);
        warnings.push_back(message);
    };
    Driver driver(std::make_shared<Scene>(test::boxRoom(rho, 1.0, 1.0)), DriverOptions{}, context);
    driver.setMesher(chooseKernel<Mesher>("none", "test"));
    driver.setFormFactors(chooseKernel<FormFactorKernel>("exact", "test"));
    driver.setSolver(chooseKernel<Solver>(spec, "test"));
    const SolveSummary summary = driver.solve();
    const auto latest = driver.latest();
    const Mesh& mesh = latest->mesh ? *latest->mesh : driver.mesh();
    RadiositySystem system{mesh};
    std::vector<Rgb> emission;
    for (const Element& e : mesh.elements) emission.push_back(e.emission);
    const double bound = power(system, emission) / (1.0 - rho);
    double allowed = 1.01 * summary.residual * bound + 1e-9 * bound;
    if (isStochastic(spec)) {
        double variance = 0.0;
        for (std::size_t i = 0; i < mesh.size(); ++i)
            for (int c = 0; c < 3; ++c) variance += std::pow(mesh.elements[i].area * latest->standard_error[i][c], 2);
        allowed = 5.0 * std::sqrt(variance) + stochasticBias(driver, summary, rho, 0) * mesh.elements[0].area * 3.0;
    }
    const double got = power(system, latest->radiosity);
    if (got > bound + allowed) EXPECT_FALSE(warnings.empty()) << spec << ": sum A B " << got << " exceeds " << bound << " + " << allowed << " silently";
}

TEST_P(EverySolver, IterationZeroIsEmissionAndResidualFalls) {
    auto driver = test::makeDriver(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.5", "exact", GetParam());
    driver->solve();
    const auto history = driver->history();
    ASSERT_FALSE(history.empty());
    EXPECT_EQ(history.front()->iteration, 0);
    const Mesh& mesh = history.front()->mesh ? *history.front()->mesh : driver->mesh();  // its own elements, if any
    ASSERT_EQ(history.front()->radiosity.size(), mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) EXPECT_EQ(history.front()->radiosity[i], mesh.elements[i].emission);
    const auto& curve = driver->convergence();
    EXPECT_LT(curve.back().residual, curve.front().residual);
}

std::string name(const ::testing::TestParamInfo<std::string>& info) {
    std::string out;
    for (char c : info.param) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return out;
}

INSTANTIATE_TEST_SUITE_P(Registered, EverySolver, ::testing::ValuesIn(test::solverSpecs(1e-8)), name);

TEST(Solvers, JacobiNeedsAboutTwiceTheSweepsOfGaussSeidel) {
    // REFERENCE.md: Jacobi needs ln(tol)/ln(rho) sweeps in a closed uniform room.
    const Scene scene = test::boxRoom(0.9, 1.0, 0.0);
    auto jacobi = test::makeDriver(scene, "uniform:max_edge=0.5", "exact", "jacobi:tolerance=1e-6");
    auto gauss = test::makeDriver(scene, "uniform:max_edge=0.5", "exact", "gauss_seidel:tolerance=1e-6");
    const long j = jacobi->solve().iterations, g = gauss->solve().iterations;
    EXPECT_NEAR(double(j), std::log(1e-6) / std::log(0.9), 25.0);
    EXPECT_LT(double(g), 0.75 * double(j));
}

TEST(Solvers, ASweepIsItsRowStepsOneAfterAnother) {
    // The sweeps gather kGatherRows rows at a time (Gauss-Seidel with an in-block
    // correction); they must give what N single-row steps give, up to rounding. Coloured and
    // grey rooms, N not a multiple of kGatherRows, an emitter with rho = 0 (skipped rows).
    for (bool grey : {false, true}) {
        Scene scene = test::boxRoom(0.6, 0.0, 0.0, Vec3(2.0, 1.0, 1.5));
        scene.surfaces[1].emitted_radiosity = grey ? Rgb(2.0) : Rgb(3.0, 2.0, 1.0);
        scene.surfaces[1].reflectance = Rgb(0.0);
        if (!grey) scene.surfaces[2].reflectance = Rgb(0.8, 0.1, 0.1);
        for (const char* mesher : {"none", "uniform:max_edge=0.5", "uniform:max_edge=0.3"}) {
            for (const char* solver : {"gauss_seidel", "jacobi"}) {
                auto sweep = test::makeDriver(scene, mesher, "exact", std::string(solver) + ":step=sweep,tolerance=0,max_iterations=2");
                sweep->solve();
                const std::size_t n = sweep->mesh().size();
                auto rows = test::makeDriver(scene, mesher, "exact",
                                             std::string(solver) + ":step=row,tolerance=0,max_iterations=" + std::to_string(2 * n));
                rows->solve();
                const auto& b_sweep = sweep->latest()->radiosity;
                const auto& b_rows = rows->latest()->radiosity;
                for (std::size_t i = 0; i < n; ++i)
                    for (int c = 0; c < 3; ++c)
                        ASSERT_NEAR(b_sweep[i][c], b_rows[i][c], 1e-13 * (1.0 + std::abs(b_rows[i][c])))
                            << solver << " " << mesher << " grey=" << grey << " element " << i << " of " << n;
                // And the residual the sweep reports is the exact one of its B.
                EXPECT_NEAR(sweep->latest()->residual, rows->latest()->residual,
                            1e-12 + 1e-9 * rows->latest()->residual) << solver << " " << mesher;
            }
        }
    }
}

TEST(Solvers, MaxIterationsStopsWithoutConverging) {
    auto driver = test::makeDriver(test::boxRoom(0.9, 1.0, 0.0), "none", "exact", "jacobi:tolerance=1e-12,max_iterations=3");
    const SolveSummary summary = driver->solve();
    EXPECT_FALSE(summary.converged);
    EXPECT_EQ(summary.iterations, 3);
}

TEST(Solvers, DivergenceIsANumericalError) {
    // rho = 1.5 in a closed room (impossible input, built in code): Jacobi grows without bound.
    auto driver = test::makeDriver(test::boxRoom(1.5, 1.0, 0.0), "none", "exact", "jacobi:tolerance=1e-9,max_iterations=100000");
    EXPECT_THROW(driver->solve(), NumericalError);
}

TEST(Solvers, SouthwellShootsTheMostUnshotPowerAndComputesOnlyThoseRows) {
    auto driver = test::makeDriver(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.25", "exact",
                                   "southwell:max_iterations=5,tolerance=0,rows_ahead=0");
    driver->solve();
    EXPECT_LE(driver->formFactors().rowsComputed(), 5u);
    // The first shot is from a floor element (the only emitters), all of equal power.
    const auto history = driver->history();
    ASSERT_GE(history.size(), 2u);
    EXPECT_EQ(driver->mesh().elements[std::size_t(history[1]->last_element)].surface, 0);
    EXPECT_FALSE(std::isnan(driver->convergence().back().unshot_power));
}

// Rows computed ahead (in parallel, for the next shooters) change no number, and are bounded:
// each missing row brings at most rows_ahead others.
TEST(Solvers, SouthwellRowsAheadChangeNothingButWhenRowsAreComputed) {
    const Scene room = test::boxRoom(0.5, 1.0, 0.0);
    auto on_demand = test::makeDriver(room, "uniform:max_edge=0.25", "exact", "southwell:max_iterations=21,tolerance=0,rows_ahead=0");
    auto ahead = test::makeDriver(room, "uniform:max_edge=0.25", "exact", "southwell:max_iterations=21,tolerance=0,rows_ahead=7");
    on_demand->solve();
    ahead->solve();
    EXPECT_EQ(on_demand->latest()->radiosity, ahead->latest()->radiosity);
    const std::size_t shot_rows = on_demand->formFactors().rowsComputed();
    EXPECT_GT(ahead->formFactors().rowsComputed(), shot_rows);
    EXPECT_LE(ahead->formFactors().rowsComputed(), 8 * shot_rows);
}

}  // namespace
}  // namespace rad
