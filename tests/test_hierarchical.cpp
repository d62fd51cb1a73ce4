// hierarchical radiosity (kernels/solvers/hierarchical.cpp): what the method promises beyond
// the conformance suites (which run it as every other solver): its error falls as epsilon
// falls, its links grow about linearly in its leaves (not as N^2), its leaves tile the input,
// the same seed gives the same bits on any thread count, and a run can be cancelled.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "accuracy/error_measure.h"
#include "accuracy/reference.h"
#include "core/errors.h"
#include "core/geometry.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

const Scene& cornellBox() {
    static const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    return scene;
}

// The floor cut along the blocks' footprints (D0 contact boundaries) and nothing else: the roots.
constexpr const char* kRoots = "discontinuity:max_edge=1,vertex_edge=false,edge_vertex=false";

struct HierarchicalRun {
    double worst = 0, mean = 0;
    std::size_t leaves = 0, links = 0;
    nlohmann::json stats;  // run.json's solver_statistics
    std::size_t elements = 0;  // of the solution's mesh
};

HierarchicalRun solveCornell(const std::string& parameters) {
    auto driver = test::makeDriver(cornellBox(), kRoots, "exact", "hierarchical:" + parameters);
    EXPECT_TRUE(driver->solve().converged);
    const Reference reference = readReference(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/reference.json");
    const auto latest = driver->latest();
    const ErrorReport error = measureError(*latest->mesh, latest->radiosity, reference);
    const nlohmann::json stats = driver->solverStatistics();
    return {error.surface_max, error.surface_mean, stats.at("leaves").get<std::size_t>(), stats.at("links").get<std::size_t>(),
            stats, latest->mesh->size()};
}

TEST(Hierarchical, ErrorFallsAsEpsilonFalls) {
    std::vector<HierarchicalRun> runs;
    for (const char* epsilon : {"1e-3", "2e-4", "2e-5"}) runs.push_back(solveCornell(std::string("epsilon=") + epsilon));
    for (std::size_t k = 1; k < runs.size(); ++k) {
        EXPECT_LT(runs[k].mean, runs[k - 1].mean) << "epsilon step " << k;
        EXPECT_GT(runs[k].leaves, runs[k - 1].leaves);
    }
    // The default epsilon against the path-traced reference (issue 11's accuracy target: 2% worst, 0.5% mean).
    EXPECT_LT(runs.back().worst, 0.02);
    EXPECT_LT(runs.back().mean, 0.005);
}

// gather=leaf: every leaf gathers through its own and its ancestors' links at its own F, so in
// the closed furnace (B = E / (1 - rho) on every element, REFERENCE.md) each leaf's row sums to 1
// up to the Gauss rule's error (about 1e-5) whatever the roots. Measured: 0.00% at rho 0.5 and at
// most 0.04% at rho 0.99 on every element, every mesher. gather=node on the same roots gathered
// up to 1.39 in a corner leaf: 19.6% (none) and 27% (adaptive) off at rho 0.5, 2.3x to 20x at 0.99.
TEST(Hierarchical, LeafGatheringHoldsTheFurnaceOnEveryElement) {
    for (const double rho : {0.5, 0.99}) {
        const double expected = 1.0 / (1.0 - rho);
        // adaptive from a 0.2 grid without contact splits (its defaults until issue 22's mend): on
        // today's default adaptive mesh (contact splits, a finer start) the leaves' row sums are
        // 0.99967 to 1.0001 (measured), the Gauss rule's error on the contact-split leaves, while
        // every element still holds the furnace within 1%. Left open in issue 22.
        for (const char* mesher : {"none", "uniform:max_edge=0.25", "adaptive:max_edge=0.2,contact=false", "discontinuity"}) {
            if (rho > 0.9 && std::string(mesher) != "none") continue;  // rho 0.99: the coarsest roots (the hardest case), for time
            auto driver = test::makeDriver(test::boxRoom(rho, 1.0, 1.0), mesher, "exact",
                                           "hierarchical:gather=leaf,tolerance=" + test::num(1e-4 * (1.0 - rho)));
            ASSERT_TRUE(driver->solve().converged) << mesher;
            for (const Rgb& b : driver->latest()->radiosity)
                ASSERT_NEAR(b.r, expected, 0.01 * expected) << mesher << " rho " << rho;
            const nlohmann::json sums = driver->solverStatistics().at("gathered_form_factor");
            EXPECT_NEAR(sums.at("max").get<double>(), 1.0, 1e-4) << mesher;
            EXPECT_NEAR(sums.at("min").get<double>(), 1.0, 1e-4) << mesher;
        }
    }
}

// gather=node creates energy on the furnace's coarse roots, and says so (never silently).
TEST(Hierarchical, NodeGatheringWarnsThatItCreatesEnergy) {
    std::vector<std::string> warnings;
    RunContext context;
    context.warn = [&](const std::string& message) { warnings.push_back(message); };
    Driver driver(std::make_shared<Scene>(test::boxRoom(0.5, 1.0, 1.0)), DriverOptions{}, context);
    driver.setMesher(chooseKernel<Mesher>("none", "test"));
    driver.setFormFactors(chooseKernel<FormFactorKernel>("exact", "test"));
    driver.setSolver(chooseKernel<Solver>("hierarchical:gather=node", "test"));
    driver.solve();
    EXPECT_GT(driver.solverStatistics().at("gathered_form_factor").at("max").get<double>(), 1.2);  // measured 1.30
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings.front().find("create energy"), std::string::npos) << warnings.front();
}

// bench_hierarchical's configuration (issue 11): the variation oracle at epsilon 4e-5 with 32 visibility rays.
constexpr const char* kVariation = "oracle=variation,epsilon=4e-5,visibility_rays=32";

// The variation oracle splits a link by the power it may bring wrongly (F's quadrature error over
// the receiver, the visibility's uncertainty, the source's spread of B), not by all the power it
// brings: on the Cornell box it meets the same accuracy targets as BF with far fewer links.
TEST(Hierarchical, VariationOracleMeetsTheTargetsWithFewerLinksThanBF) {
    const HierarchicalRun bf = solveCornell("epsilon=2e-5");
    const HierarchicalRun variation = solveCornell(kVariation);
    std::printf("BF: %zu links, %zu leaves, worst %.2f%%, mean %.3f%%; variation: %zu links, %zu leaves, worst %.2f%%, "
                "mean %.3f%%\n", bf.links, bf.leaves, 100 * bf.worst, 100 * bf.mean, variation.links, variation.leaves,
                100 * variation.worst, 100 * variation.mean);
    EXPECT_LT(variation.worst, 0.02);
    EXPECT_LT(variation.mean, 0.005);
    EXPECT_LT(variation.links, bf.links / 3);  // measured: 12,161 against 105,300
    // And its error falls as its epsilon falls.
    const HierarchicalRun finer = solveCornell("oracle=variation,epsilon=5e-6,visibility_rays=32");
    EXPECT_LT(finer.mean, variation.mean);
    EXPECT_LT(finer.worst, variation.worst);
}

// Issue 11's targets on the Cornell box, links per leaf with the errors: <= 10 links per leaf
// (links = every link stored once refinement is over, leaves = the solution's elements, as
// run.json reports them), worst surface <= 2%, area-weighted mean <= 0.5%. Measured: 1,232
// leaves, 12,161 links (9.87 per leaf), worst 0.88% (floor), mean 0.456% (with --seed 2 to 6:
// 9.78 to 9.96 per leaf, worst <= 0.89%, mean <= 0.47%). The variation oracle
// stores no link the rays saw wholly hidden (it carries nothing); BF keeps them (12,726 of its
// 105,300 links) for its later passes.
TEST(Hierarchical, CornellBoxMeetsTheLinksPerLeafTargetWithTheErrorTargets) {
    const HierarchicalRun run = solveCornell(kVariation);
    const double per_leaf = double(run.links) / double(run.leaves);
    std::printf("%zu leaves, %zu links (%.2f per leaf), worst %.2f%%, mean %.3f%%\n", run.leaves, run.links, per_leaf,
                100 * run.worst, 100 * run.mean);
    EXPECT_EQ(run.leaves, run.elements);
    EXPECT_DOUBLE_EQ(run.stats.at("links_per_leaf").get<double>(), per_leaf);
    EXPECT_LE(per_leaf, 10.0);            // measured 9.87
    EXPECT_GT(run.leaves, 1000u);         // measured 1,232: the solution is refined, not coarse
    EXPECT_LE(run.worst, 0.02);           // measured 0.88%
    EXPECT_LE(run.mean, 0.005);           // measured 0.456%
    EXPECT_EQ(run.stats.at("hidden_links").get<std::size_t>(), 0u);
    // BF at its default epsilon keeps its hidden links, and needs more than twice the links per leaf.
    const HierarchicalRun bf = solveCornell("epsilon=2e-5");
    EXPECT_GT(bf.stats.at("hidden_links").get<std::size_t>(), 0u);  // measured 12,726
    EXPECT_GT(bf.stats.at("links_per_leaf").get<double>(), 20.0);   // measured 26.3
}

TEST(Hierarchical, LinksGrowLinearlyInTheLeavesAtAFixedEpsilon) {
    // More leaves from a smaller min_area, epsilon fixed: links ~ leaves^s with s about 1 (a full
    // matrix: 2). (A smaller epsilon instead raises the links per leaf as 1/epsilon: each node
    // links to the nodes of one distance shell, about 1/epsilon of them; Hanrahan et al. 1991.)
    std::vector<HierarchicalRun> runs;
    for (const char* min_area : {"1e-3", "3e-4", "1e-4"}) runs.push_back(solveCornell(std::string("min_area=") + min_area));
    ASSERT_GT(runs.back().leaves, 3 * runs.front().leaves / 2);
    const double slope = std::log(double(runs.back().links) / double(runs.front().links)) /
                         std::log(double(runs.back().leaves) / double(runs.front().leaves));
    EXPECT_LT(slope, 1.3) << "links " << runs.front().links << " -> " << runs.back().links << ", leaves "
                          << runs.front().leaves << " -> " << runs.back().leaves;
}

TEST(Hierarchical, LeavesTileTheirElementsAndCarryTheirParents) {
    auto driver = test::makeDriver(cornellBox(), "none", "exact", "hierarchical:epsilon=1e-4");
    driver->solve();
    const Mesh& input = driver->mesh();
    const auto latest = driver->latest();
    const Mesh& leaves = *latest->mesh;
    ASSERT_NE(&leaves, &input);
    ASSERT_GT(leaves.size(), input.size());
    ASSERT_EQ(latest->radiosity.size(), leaves.size());
    std::vector<double> area(input.size(), 0.0);
    for (std::size_t k = 0; k < leaves.size(); ++k) {
        const Element& e = leaves.elements[k];
        ASSERT_GE(e.parent, 0);
        ASSERT_LT(std::size_t(e.parent), input.size());
        const Element& root = input.elements[std::size_t(e.parent)];
        EXPECT_EQ(e.surface, root.surface);
        EXPECT_EQ(e.reflectance, root.reflectance);
        EXPECT_NEAR(polygonArea(leaves.polygon(k)), e.area, 1e-12);
        EXPECT_GT(glm::dot(e.normal, root.normal), 1.0 - 1e-12);
        area[std::size_t(e.parent)] += e.area;
    }
    for (std::size_t i = 0; i < input.size(); ++i) EXPECT_NEAR(area[i], input.elements[i].area, 1e-12 * input.elements[i].area);
    // Every T-vertex sits at the midpoint of the edge it is anchored to.
    ASSERT_FALSE(leaves.anchors.empty());
    for (const Anchor& a : leaves.anchors) {
        const Vec3 mid = 0.5 * (leaves.points[std::size_t(a.a)] + leaves.points[std::size_t(a.b)]);
        EXPECT_LT(glm::length(leaves.points[std::size_t(a.point)] - mid), 1e-12);
    }
}

TEST(Hierarchical, SameSeedSameBitsOnAnyThreadCount) {
    std::vector<std::vector<Rgb>> results;
    for (int threads : {1, 2, 2}) {
        DriverOptions options;
        options.threads = threads;
        options.seed = 7;
        auto driver = test::makeDriver(cornellBox(), "none", "exact", "hierarchical:epsilon=2e-4", options);
        driver->solve();
        results.push_back(driver->latest()->radiosity);
    }
    EXPECT_EQ(results[0], results[1]);
    EXPECT_EQ(results[1], results[2]);
    // The variation oracle too (its split side and its dropped hidden links are decided in order).
    std::vector<std::vector<Rgb>> variation;
    for (int threads : {1, 2}) {
        DriverOptions options;
        options.threads = threads;
        auto driver = test::makeDriver(cornellBox(), kRoots, "exact", std::string("hierarchical:") + kVariation, options);
        driver->solve();
        variation.push_back(driver->latest()->radiosity);
    }
    EXPECT_EQ(variation[0], variation[1]);
    DriverOptions other;
    other.seed = 8;
    auto driver = test::makeDriver(cornellBox(), "none", "exact", "hierarchical:epsilon=2e-4", other);
    driver->solve();
    EXPECT_NE(driver->latest()->radiosity, results[0]) << "the seed drives the visibility rays";
}

TEST(Hierarchical, ReportsItsHierarchyInItsStatistics) {
    auto driver = test::makeDriver(cornellBox(), "none", "exact", "hierarchical:epsilon=2e-4");
    driver->solve();
    const nlohmann::json stats = driver->solverStatistics();
    EXPECT_EQ(stats.at("roots").get<std::size_t>(), driver->mesh().size());
    EXPECT_EQ(stats.at("leaves").get<std::size_t>(), driver->latest()->mesh->size());
    std::size_t by_level = 0;
    for (const auto& count : stats.at("links_per_level")) by_level += count.get<std::size_t>();
    EXPECT_EQ(by_level, stats.at("links").get<std::size_t>());
    EXPECT_GT(stats.at("nodes").get<std::size_t>(), stats.at("leaves").get<std::size_t>());
    EXPECT_GT(stats.at("visibility_rays").get<std::size_t>(), 0u);  // the blocks may hide pairs
    EXPECT_GE(stats.at("refinement_passes").get<int>(), 2);
}

TEST(Hierarchical, InteractionsListEveryLinkAnElementGathersThrough) {
    auto driver = test::makeDriver(cornellBox(), "none", "exact", "hierarchical:epsilon=2e-4");
    driver->solve();
    const Mesh& leaves = *driver->latest()->mesh;
    std::size_t total = 0;
    for (std::size_t k = 0; k < leaves.size(); ++k) {
        const std::vector<Interaction> links = driver->interactions(k);
        for (const Interaction& link : links) {
            EXPECT_GE(link.source.size(), 3u);
            EXPECT_GE(link.form_factor, 0.0);
            EXPECT_LE(link.receiver_level, 12);
        }
        total += links.size();
    }
    // Every leaf gathers from somewhere (the light's leaves too: they see the room), and a link at
    // a level above the leaves serves every leaf below it, so the sum exceeds the links held.
    EXPECT_GT(total, driver->solverStatistics().at("links").get<std::size_t>());
    EXPECT_TRUE(driver->interactions(leaves.size()).empty());
    auto plain = test::makeDriver(cornellBox(), "none", "exact", "jacobi");
    plain->solve();
    EXPECT_TRUE(plain->interactions(0).empty());
}

// Issue 14: the roots start with one link per pair of them that face each other (N^2, no
// clustering); a mesh whose initial links exceed max_root_links is refused by the solver's init
// before it builds anything, with one line naming the links, their memory and what to use instead.
// (Called here without the driver; through the driver the same check comes before the scene's
// occlusion analysis: TheDriverRefusesLucysBoxBeforeAnalysingItsOcclusion.)
std::string refusal(const Scene& scene, const std::string& mesher, const std::string& solver) {
    const auto mesher_choice = chooseKernel<Mesher>(mesher, "test");
    const Mesh mesh = mesher_choice.entry->create(mesher_choice.params)->build(scene, RunContext{});
    const auto solver_choice = chooseKernel<Solver>(solver, "test");
    RadiositySystem system{mesh};
    SolverState state;
    try {
        solver_choice.entry->create(solver_choice.params)->init(system, state);
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

TEST(Hierarchical, RefusesRootsWhoseInitialLinksExceedTheLimit) {
    // 344 roots: every receiver is sampled (fewer than 2,048 roots), the prediction is the facing pairs' count.
    const std::string line = refusal(cornellBox(), "uniform:max_edge=0.1", "hierarchical:max_root_links=1000");
    EXPECT_NE(line.find("the mesh's 344 roots start with about "), std::string::npos) << line;
    EXPECT_NE(line.find("max_root_links=1000"), std::string::npos) << line;
    EXPECT_NE(line.find(" GB at 24 bytes each"), std::string::npos) << line;
    EXPECT_NE(line.find("--solver stochastic_jacobi"), std::string::npos) << line;
    EXPECT_EQ(line.find('\n'), std::string::npos) << "one line";
    // Raised past the prediction, the same mesh solves.
    EXPECT_EQ(refusal(cornellBox(), "uniform:max_edge=0.1", "hierarchical:max_root_links=100000,epsilon=1e-3"), "");
}

TEST(Hierarchical, RefusesLucysBoxWithItsInitialLinksAtOnce) {
    // Lucy's box with its input polygons as roots: 33,343 roots, 1.1e9 pairs of which about 2e8
    // face each other (issue 14: it ran for hours at the first block of refinement before).
    const Scene lucy = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/lucy_box/lucy_box.json");
    const auto start = std::chrono::steady_clock::now();
    const std::string line = refusal(lucy, "none", "hierarchical");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s (%.2f s)\n", line.c_str(), seconds);
    EXPECT_NE(line.find("the mesh's 33343 roots start with about 2."), std::string::npos) << line;  // measured 2.05e+08
    EXPECT_NE(line.find("max_root_links=25000000"), std::string::npos) << line;
    EXPECT_LT(seconds, 20.0);  // measured 0.75 s (meshing included)
}

// Through the driver the refusal comes before the scene's occlusion analysis (the driver asks
// the solver, Solver::checkFits, first): Lucy's box was analysed for 25 s before it was refused.
TEST(Hierarchical, TheDriverRefusesLucysBoxBeforeAnalysingItsOcclusion) {
    const Scene lucy = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/lucy_box/lucy_box.json");
    std::vector<std::string> stages;
    RunContext context;
    context.progress = [&](const std::string& stage, double) {
        if (stages.empty() || stages.back() != stage) stages.push_back(stage);
    };
    Driver driver(std::make_shared<Scene>(lucy), DriverOptions{}, context);
    driver.setMesher(chooseKernel<Mesher>("none", "test"));
    driver.setFormFactors(chooseKernel<FormFactorKernel>("hemicube", "test"));
    driver.setSolver(chooseKernel<Solver>("hierarchical", "test"));
    std::string line;
    try {
        driver.solve();
    } catch (const UserError& e) {
        line = e.what();
    }
    EXPECT_NE(line.find("the mesh's 33343 roots start with about 2."), std::string::npos) << line;
    EXPECT_EQ(std::find(stages.begin(), stages.end(), "occlusion"), stages.end()) << "the occlusion analysis ran first";
}

TEST(Hierarchical, CancelMidRunThrowsCancelled) {
    auto scene = std::make_shared<Scene>(cornellBox());
    RunContext context;
    CancelToken cancel = context.cancel;  // shares the flag
    Driver driver(scene, DriverOptions{}, context);
    driver.setMesher(chooseKernel<Mesher>("none", "test"));
    driver.setSolver(chooseKernel<Solver>("hierarchical:epsilon=1e-7,min_area=1e-7", "test"));  // minutes of refinement
    std::thread stopper([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        cancel.cancel();
    });
    const auto start = std::chrono::steady_clock::now();
    EXPECT_THROW(driver.solve(), Cancelled);
    stopper.join();
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
}

}  // namespace
}  // namespace rad
