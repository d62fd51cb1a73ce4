// Simulate only the effects a scene calls for (issue 6): on scenes that trigger each
// shortcut the analysis says the effect is not needed and the result equals the forced
// full computation (--effects all); on scenes that must not trigger it, it says so.
#include <gtest/gtest.h>

#include "scene_builders.h"

namespace rad {
namespace {

std::unique_ptr<Driver> run(const Scene& scene, const std::string& mesher, const std::string& ff,
                            const std::string& solver, bool full) {
    RunContext context;
    context.full_computation = full;
    auto driver = std::make_unique<Driver>(std::make_shared<Scene>(scene), DriverOptions{}, context);
    driver->setMesher(chooseKernel<Mesher>(mesher, "test"));
    driver->setFormFactors(chooseKernel<FormFactorKernel>(ff, "test"));
    driver->setSolver(chooseKernel<Solver>(solver, "test"));
    driver->solve();
    return driver;
}

void expectSameRadiosity(Driver& a, Driver& b, double relative) {
    const auto& x = a.latest()->radiosity;
    const auto& y = b.latest()->radiosity;
    ASSERT_EQ(x.size(), y.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(x[i][c], y[i][c], relative * std::max(std::abs(y[i][c]), 1e-300)) << i;
}

// A box room with a floating cube inside (6 outward quads): something can block.
Scene roomWithBlocker() {
    Scene scene = test::boxRoom(0.5, 1.0, 0.0, Vec3(2.0, 1.0, 2.0));
    scene.surfaces.push_back({"block", Rgb(0.5), Rgb(0.0)});
    const int s = int(scene.surfaces.size()) - 1;
    const Vec3 o(0.8, 0.3, 0.8);
    const double d = 0.4;
    // Outward faces: the box faces of test::boxRoom turned around.
    scene.polygons.push_back(test::quad(o, {d, 0, 0}, {0, 0, d}, s));                  // bottom, -y
    scene.polygons.push_back(test::quad(o + Vec3(0, d, 0), {0, 0, d}, {d, 0, 0}, s));  // top, +y
    scene.polygons.push_back(test::quad(o, {0, 0, d}, {0, d, 0}, s));                  // x0, -x
    scene.polygons.push_back(test::quad(o + Vec3(d, 0, 0), {0, d, 0}, {0, 0, d}, s));  // x1, +x
    scene.polygons.push_back(test::quad(o, {0, d, 0}, {d, 0, 0}, s));                  // z0, -z
    scene.polygons.push_back(test::quad(o + Vec3(0, 0, d), {d, 0, 0}, {0, d, 0}, s));  // z1, +z
    return scene;
}

TEST(Effects, ConvexRoomNeedsNoVisibilityAndAutoIsExact) {
    const Scene room = test::boxRoom(0.5, 1.0, 0.0);
    auto autoRun = run(room, "uniform:max_edge=0.5", "auto", "direct", false);
    EXPECT_FALSE(autoRun->effects().visibility.simulated);
    auto exactRun = run(room, "uniform:max_edge=0.5", "exact", "direct", false);
    expectSameRadiosity(*autoRun, *exactRun, 1e-12);
    EXPECT_EQ(autoRun->formFactors().kernel().statistics()["visibility_pairs"], 0);
}

TEST(Effects, ShadowRaysOfUnblockedPairsAreSkippedWithTheSameResult) {
    // montecarlo pairs: in a convex room every shadow ray would be unblocked; skipping
    // them leaves the estimate unchanged, bit for bit (same seed, same samples).
    const Scene room = test::boxRoom(0.5, 1.0, 0.0);
    const std::string mc = "montecarlo:strategy=pairs,samples=16,seed=3";
    auto skipped = run(room, "uniform:max_edge=0.5", mc, "direct", false);
    auto traced = run(room, "uniform:max_edge=0.5", mc, "direct", true);
    EXPECT_TRUE(traced->effects().visibility.simulated);
    EXPECT_EQ(skipped->formFactors().kernel().statistics()["shadow_rays"], 0);
    EXPECT_GT(traced->formFactors().kernel().statistics()["shadow_rays"], 0);
    expectSameRadiosity(*skipped, *traced, 0.0);
}

TEST(Effects, RoomWithABlockerKeepsVisibility) {
    const Scene scene = roomWithBlocker();
    auto driver = run(scene, "none", "auto:resolution=64", "direct", false);
    EXPECT_TRUE(driver->effects().visibility.simulated);
    const auto stats = driver->formFactors().kernel().statistics();
    EXPECT_GT(stats["visibility_pairs"].get<long>(), 0);
    EXPECT_GT(stats["exact_pairs"].get<long>(), 0);  // pairs no block can come between stay exact
}

TEST(Effects, GreySceneSolvesOneChannelWithTheSameResult) {
    const Scene grey = test::boxRoom(0.6, 1.0, 0.0, Vec3(1.0, 2.0, 1.5));
    for (const char* solver : {"direct", "jacobi:tolerance=1e-10", "gauss_seidel:tolerance=1e-10,step=row", "southwell"}) {
        auto shortcut = run(grey, "uniform:max_edge=0.5", "exact", solver, false);
        auto full = run(grey, "uniform:max_edge=0.5", "exact", solver, true);
        EXPECT_FALSE(shortcut->effects().color.simulated);
        EXPECT_TRUE(full->effects().color.simulated);
        expectSameRadiosity(*shortcut, *full, 1e-9);
        for (const Rgb& b : shortcut->latest()->radiosity) EXPECT_EQ(b.r, b.b) << solver;
    }
}

TEST(Effects, OneColouredWallKeepsThreeChannels) {
    Scene scene = test::boxRoom(0.6, 1.0, 0.0);
    scene.surfaces[2].reflectance = Rgb(0.6, 0.1, 0.1);
    auto driver = run(scene, "none", "exact", "direct", false);
    EXPECT_TRUE(driver->effects().color.simulated);
    EXPECT_GT(driver->latest()->radiosity[0].r, driver->latest()->radiosity[0].b);
}

TEST(Effects, NoReflectionMeansBEqualsEWithoutFormFactors) {
    const Scene black = test::boxRoom(0.0, 2.0, 0.0);
    for (const char* solver : {"direct", "jacobi", "gauss_seidel", "southwell"}) {
        auto shortcut = run(black, "uniform:max_edge=0.5", "exact", solver, false);
        auto full = run(black, "uniform:max_edge=0.5", "exact", solver, true);
        EXPECT_FALSE(shortcut->effects().interreflection.simulated);
        EXPECT_EQ(shortcut->formFactors().rowsComputed(), 0u) << solver;
        expectSameRadiosity(*shortcut, *full, 1e-12);
        for (std::size_t i = 0; i < shortcut->mesh().size(); ++i)
            EXPECT_EQ(shortcut->latest()->radiosity[i], shortcut->mesh().elements[i].emission);
    }
}

TEST(Effects, OneReflectiveSurfaceKeepsInterreflection) {
    Scene scene = test::boxRoom(0.0, 1.0, 0.0);
    scene.surfaces[1].reflectance = Rgb(0.5);
    auto driver = run(scene, "none", "exact", "direct", false);
    EXPECT_TRUE(driver->effects().interreflection.simulated);
    EXPECT_GT(driver->latest()->radiosity[1].r, 0.0);
}

TEST(Effects, RowsWithZeroReflectanceAreNeverGathered) {
    Scene scene = test::boxRoom(0.5, 1.0, 0.0);
    scene.surfaces[0].reflectance = Rgb(0.0);  // the emitting floor absorbs everything
    scene.surfaces[3].reflectance = Rgb(0.0);
    for (const char* solver : {"direct", "jacobi:tolerance=1e-12", "gauss_seidel:tolerance=1e-12"}) {
        auto shortcut = run(scene, "uniform:max_edge=0.5", "exact", solver, false);
        auto full = run(scene, "uniform:max_edge=0.5", "exact", solver, true);
        EXPECT_EQ(shortcut->formFactors().rowsComputed(), 16u) << solver;  // 4 of 6 faces x 4 elements
        EXPECT_EQ(full->formFactors().rowsComputed(), 24u) << solver;
        expectSameRadiosity(*shortcut, *full, 1e-9);
    }
}

TEST(Effects, NoEmitterGivesZeroAtOnceWithAWarning) {
    const Scene dark = test::boxRoom(0.5, 0.0, 0.0);
    std::vector<std::string> warnings;
    RunContext context;
    context.warn = [&](const std::string& w) { warnings.push_back(w); };
    Driver driver(std::make_shared<Scene>(dark), DriverOptions{}, context);
    driver.setMesher(chooseKernel<Mesher>("uniform:max_edge=0.5", "t"));
    driver.setSolver(chooseKernel<Solver>("jacobi", "t"));
    const SolveSummary summary = driver.solve();
    EXPECT_FALSE(driver.effects().emitters.simulated);
    EXPECT_TRUE(summary.converged);
    EXPECT_EQ(summary.iterations, 0);
    EXPECT_EQ(driver.formFactors().rowsComputed(), 0u);
    for (const Rgb& b : driver.latest()->radiosity) EXPECT_EQ(b, Rgb(0.0));
    ASSERT_FALSE(warnings.empty());
    EXPECT_NE(warnings.back().find("nothing emits"), std::string::npos);
    auto full = run(dark, "uniform:max_edge=0.5", "exact", "jacobi", true);
    expectSameRadiosity(driver, *full, 0.0);
}

// What a kernel asks of the occlusion analysis is a trait of its registry entry, and the driver
// makes no more: after a solve in a room with a blocker, the pair table has rows only when the
// form-factor kernel or the solver says OcclusionUse::Pairs (every registered kernel).
TEST(Effects, OnlyAKernelThatAsksForPairsGetsRowsOfThePairTable) {
    const Scene scene = roomWithBlocker();
    auto rowsAfter = [&](const std::string& ff, const std::string& solver) {
        auto driver = run(scene, "none", ff, solver, false);
        EXPECT_TRUE(driver->effects().visibility.simulated) << ff << " " << solver;
        return driver->occlusion().rowsComputed();
    };
    for (const auto& [name, entry] : registry<FormFactorKernel>().entries()) {
        SCOPED_TRACE(name);
        const std::string spec = name == "montecarlo" ? "montecarlo:strategy=pairs,samples=64" : name;
        const std::size_t rows = rowsAfter(spec, "jacobi");  // jacobi itself reads no pairs
        if (entry.traits.occlusion == OcclusionUse::Pairs) EXPECT_GT(rows, 0u);
        else EXPECT_EQ(rows, 0u);
    }
    for (const auto& [name, entry] : registry<Solver>().entries()) {
        SCOPED_TRACE(name);
        const std::size_t rows = rowsAfter("exact", name);  // exact reads none: the scene-level answer only
        if (entry.traits.occlusion == OcclusionUse::Pairs) EXPECT_GT(rows, 0u);
        else EXPECT_EQ(rows, 0u);
    }
}

TEST(Effects, JsonHasEveryDecisionWithAReason) {
    auto driver = run(test::boxRoom(0.5, 1.0, 0.0), "none", "exact", "direct", false);
    const auto json = driver->effects().toJson();
    for (const char* key : {"visibility", "color", "interreflection", "emitters"}) {
        ASSERT_TRUE(json.contains(key)) << key;
        EXPECT_TRUE(json[key]["simulated"].is_boolean());
        EXPECT_FALSE(json[key]["reason"].get<std::string>().empty());
    }
}

}  // namespace
}  // namespace rad
