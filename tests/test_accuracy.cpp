// The error measure (accuracy/error_measure.h): exact on constructed references, the
// smooth reconstruction reproduces linear fields, probes land in the element that holds them
// (and holders found once give the same report),
// and every registered solver's error on the furnace is zero against its analytic reference.
#include <gtest/gtest.h>

#include <cmath>

#include "accuracy/error_measure.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

using namespace rad;

namespace {

// The furnace's analytic reference: B = E / (1 - rho) on every surface and at every probe.
Reference analyticBox(const Scene& scene, const Rgb& value, int probes_per_face) {
    Reference reference;
    reference.scene_name = scene.name;
    reference.method = "analytic";
    for (const Surface& s : scene.surfaces) reference.surfaces.push_back({s.name, 1.0, value, Rgb(0.0), 0});
    for (const InputPolygon& p : scene.polygons)
        for (int k = 0; k < probes_per_face; ++k) {
            // Points spread over the face (not on element edges).
            const double u = (k % 4 + 0.37) / 4.0, v = (k / 4 % 4 + 0.61) / 4.0;
            const Vec3 point = p.vertices[0] + (p.vertices[1] - p.vertices[0]) * u + (p.vertices[3] - p.vertices[0]) * v;
            reference.probes.push_back({p.surface, point, Vec3(0.0), value, Rgb(0.0), 0});
        }
    return reference;
}

Mesh meshOf(const Scene& scene, const std::string& mesher) {
    auto driver = test::makeDriver(scene, mesher, "exact", "direct");
    return driver->mesh();
}

}  // namespace

TEST(ErrorMeasure, IsZeroForTheExactSolutionAndTheRelativeErrorOtherwise) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    const Mesh mesh = meshOf(scene, "uniform:max_edge=0.3");
    const Reference reference = analyticBox(scene, Rgb(2.0), 16);
    const ErrorReport exact = measureError(mesh, std::vector<Rgb>(mesh.size(), Rgb(2.0)), reference);
    EXPECT_EQ(exact.surface_max, 0.0);
    EXPECT_EQ(exact.surface_mean, 0.0);
    EXPECT_EQ(exact.probe_smooth_l1, 0.0);
    EXPECT_EQ(exact.probe_flat_linf, 0.0);
    EXPECT_EQ(exact.probes, 96u);
    // 10% too bright in red only: e_S = 0.1 on every surface; probes 0.2 / 6.
    const ErrorReport off = measureError(mesh, std::vector<Rgb>(mesh.size(), Rgb(2.2, 2.0, 2.0)), reference);
    EXPECT_NEAR(off.surface_max, 0.1, 1e-12);
    EXPECT_NEAR(off.surface_mean, 0.1, 1e-12);
    EXPECT_NEAR(off.surface_max_per_channel.r, 0.1, 1e-12);
    EXPECT_EQ(off.surface_max_per_channel.g, 0.0);
    EXPECT_NEAR(off.probe_flat_l1, 0.2 / 6.0, 1e-12);
    EXPECT_NEAR(off.probe_smooth_linf, 0.2 / 6.0, 1e-12);
    // One surface (the floor, 1 of 6 equal areas) 30% too dark: worst 0.3, mean 0.05.
    std::vector<Rgb> dark(mesh.size(), Rgb(2.0));
    for (std::size_t i = 0; i < mesh.size(); ++i)
        if (mesh.elements[i].surface == 0) dark[i] = Rgb(1.4);
    const ErrorReport one = measureError(mesh, dark, reference);
    EXPECT_NEAR(one.surface_max, 0.3, 1e-12);
    EXPECT_EQ(one.worst_surface, "floor");
    EXPECT_NEAR(one.surface_mean, 0.05, 1e-12);
}

// The probes' holders found once (locateProbes, what the sandbox keeps per mesh) give the
// same report as the measure that finds them itself, number for number.
TEST(ErrorMeasure, GivenProbeHoldersGiveTheSameReport) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    const Mesh mesh = meshOf(scene, "uniform:max_edge=0.3");
    const Reference reference = analyticBox(scene, Rgb(2.0), 16);
    const std::vector<long> holders = locateProbes(mesh, reference);
    ASSERT_EQ(holders.size(), reference.probes.size());
    for (std::size_t k = 0; k < holders.size(); ++k)
        EXPECT_EQ(holders[k], locateProbe(mesh, reference.probes[k].surface, reference.probes[k].position)) << k;
    std::vector<Rgb> b(mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) b[i] = Rgb(1.5 + 0.1 * double(i % 7), 2.0, 2.5 - 0.05 * double(i % 5));
    const ErrorReport found = measureError(mesh, b, reference), given = measureError(mesh, b, reference, holders);
    EXPECT_EQ(found.toJson(), given.toJson());
    EXPECT_EQ(found.element_probe_error.size(), given.element_probe_error.size());
    for (std::size_t i = 0; i < found.element_probe_error.size(); ++i)
        EXPECT_TRUE(found.element_probe_error[i] == given.element_probe_error[i] ||
                    (std::isnan(found.element_probe_error[i]) && std::isnan(given.element_probe_error[i])));
    EXPECT_THROW(measureError(mesh, b, reference, std::vector<long>(holders.size() - 1, 0)), UserError);
}

TEST(ErrorMeasure, NoiseAndLeftOutChannels) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    const Mesh mesh = meshOf(scene, "none");
    Reference reference = analyticBox(scene, Rgb(2.0, 2.0, 0.0), 4);  // blue is black: left out
    for (ReferenceSurface& s : reference.surfaces) s.standard_error = Rgb(0.02, 0.01, 0.0);
    const ErrorReport report = measureError(mesh, std::vector<Rgb>(mesh.size(), Rgb(2.0, 2.0, 5.0)), reference);
    EXPECT_EQ(report.channels_left_out, 6u);
    EXPECT_EQ(report.surface_max, 0.0);
    EXPECT_NEAR(report.noise_surface_max, 0.01, 1e-12);
    EXPECT_TRUE(report.surfaceMaxAtNoise());
    EXPECT_TRUE(std::isnan(report.surfaces[0].relative_error.b));
}

TEST(ErrorMeasure, SmoothReconstructionReproducesLinearFields) {
    // A trapezoid, a triangle and a pentagon: mean value coordinates have linear precision.
    Scene scene;
    scene.name = "shapes";
    scene.surfaces.push_back({"a", Rgb(0.5), Rgb(0.0)});
    InputPolygon trapezoid, triangle, pentagon;
    trapezoid.vertices = {{0, 0, 0}, {2, 0, 0}, {1.5, 1, 0}, {0.3, 1, 0}};
    triangle.vertices = {{3, 0, 0}, {4, 0, 0}, {3.2, 1.5, 0}};
    pentagon.vertices = {{5, 0, 0}, {6, 0, 0}, {6.5, 0.8, 0}, {5.5, 1.6, 0}, {4.6, 0.9, 0}};
    for (InputPolygon* p : {&trapezoid, &triangle, &pentagon}) scene.polygons.push_back(*p);
    const Mesh mesh = meshOf(scene, "none");
    auto field = [](const Vec3& p) { return Rgb(1.0 + 2.0 * p.x - 0.5 * p.y, 3.0 - p.x, 0.25 + p.y); };
    std::vector<Rgb> at_vertices;
    for (const Vec3& p : mesh.points) at_vertices.push_back(field(p));
    for (std::size_t e = 0; e < mesh.size(); ++e) {
        const auto polygon = mesh.polygon(e);
        for (const Vec3& point : {mesh.elements[e].centroid, 0.5 * (polygon[0] + polygon[1]), polygon[2],
                                  0.7 * mesh.elements[e].centroid + 0.3 * polygon[1]}) {
            const Rgb value = interpolateInElement(mesh, long(e), at_vertices, point);
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(value[c], field(point)[c], 1e-12) << "element " << e;
        }
        EXPECT_EQ(locateProbe(mesh, 0, mesh.elements[e].centroid), long(e));
    }
}

TEST(ErrorMeasure, EverySolverIsExactOnTheFurnaceAgainstItsAnalyticReference) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    const Reference reference = analyticBox(scene, Rgb(2.0), 16);
    for (const std::string& solver : test::solverSpecs(1e-10)) {
        auto driver = test::makeDriver(scene, "uniform:max_edge=0.25", "exact", solver);
        // Exact for the solvers that converge to a tolerance; a stochastic solver's furnace error is
        // held to its own standard errors in test_stochastic.cpp.
        if (driver->solver().entry->traits.error_model == ErrorModel::Stochastic) continue;
        driver->solve();
        const auto latest = driver->latest();
        const ErrorReport report = measureError(*latest->mesh, latest->radiosity, reference);
        // A solver with elements and form factors of its own (hierarchical) is held to what 1% off
        // in its row sums does at rho 0.5: rho delta / (1 - rho (1 + delta)) (test_solvers.cpp).
        const bool own = latest->mesh.get() != &driver->mesh();
        // Its points err more than its surface means: a leaf gathers through its ancestors' links as
        // if uniform over them, so a single leaf's row sum may be off by a few percent (4% allowed).
        const double allowed = own ? 0.5 * 0.01 / (1.0 - 0.5 * 1.01) : 1e-5;
        const double allowed_point = own ? 0.5 * 0.04 / (1.0 - 0.5 * 1.04) : 1e-5;
        EXPECT_LT(report.surface_max, allowed) << solver;
        EXPECT_LT(report.probe_smooth_linf, allowed_point) << solver;
    }
}

TEST(ErrorMeasure, RefusesAReferenceOfAnotherScene) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    const Mesh mesh = meshOf(scene, "none");
    Reference reference = analyticBox(scene, Rgb(2.0), 1);
    reference.surfaces[2].name = "door";
    EXPECT_THROW(measureError(mesh, std::vector<Rgb>(mesh.size(), Rgb(2.0)), reference), UserError);
}

// The shipped Cornell box reference against hemicube-256 solutions on finer and finer meshes:
// the error falls with the mesh (until the hemicube's point-to-area floor, near 1%, which is
// still far above the reference's noise of 0.1%).
TEST(ErrorMeasure, CornellBoxErrorFallsAsTheMeshIsRefined) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const Reference reference = readReference(defaultReferencePath(scene));
    ASSERT_EQ(reference.scene_hash, hashScene(scene)) << "scenes/cornell_box/reference.json is stale";
    std::vector<ErrorReport> reports;
    for (const char* mesh : {"uniform:max_edge=0.2", "uniform:max_edge=0.1", "uniform:max_edge=0.05"}) {
        auto driver = test::makeDriver(scene, mesh, "hemicube:resolution=256", "southwell:tolerance=1e-5");
        driver->solve();
        reports.push_back(measureError(driver->mesh(), driver->latest()->radiosity, reference));
        std::printf("%s: %zu elements, worst surface %.2f%% (%s), mean %.2f%%, probes %.2f%% (noise %.2f%%, %.2f%%)\n",
                    mesh, driver->mesh().size(), 100 * reports.back().surface_max, reports.back().worst_surface.c_str(),
                    100 * reports.back().surface_mean, 100 * reports.back().probe_smooth_l1,
                    100 * reports.back().noise_surface_max, 100 * reports.back().noise_probe_l1);
    }
    for (std::size_t k = 1; k < reports.size(); ++k) {
        EXPECT_LT(reports[k].surface_mean, reports[k - 1].surface_mean) << k;
        EXPECT_LT(reports[k].probe_smooth_l1, reports[k - 1].probe_smooth_l1) << k;
        EXPECT_LT(reports[k].probe_flat_l1, reports[k - 1].probe_flat_l1) << k;
    }
    EXPECT_LT(reports.back().surface_max, reports.front().surface_max);
    EXPECT_LT(reports.back().surface_max, 0.03);  // 1,287 elements: within 3% on every surface
    EXPECT_LT(reports.back().noise_surface_max, 0.002);  // the reference is ten times finer than that
    EXPECT_FALSE(reports.back().surfaceMaxAtNoise());
}
