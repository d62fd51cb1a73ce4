// Meshes that change during a run: the `adaptive` mesher's refinements through the driver
// (parents, areas, snapshots of each mesh), its T-vertices (anchored: no crack in Gouraud
// display), the warm start after a refinement, and its accuracy against the Cornell box's
// reference beside a uniform mesh.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "accuracy/error_measure.h"
#include "accuracy/reference.h"
#include "io/output.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"
#include "solvers/solver_support.h"

namespace rad {
namespace {

const std::string kCornell = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";

std::unique_ptr<Driver> solveCornell(const std::string& mesher, const std::string& solver = "gauss_seidel:tolerance=1e-7",
                                     const std::string& form_factors = "hemicube:resolution=64") {
    auto driver = test::makeDriver(loadScene(kCornell), mesher, form_factors, solver);
    driver->solve();
    return driver;
}

TEST(Adaptive, RefinesDuringTheRunKeepingParentsAreasAndEverySnapshotsMesh) {
    auto driver = solveCornell("adaptive:max_edge=0.2,threshold=0.05,refinements=2");
    const auto& refinements = driver->refinements();
    ASSERT_EQ(refinements.size(), 2u);
    EXPECT_TRUE(driver->summary().converged);
    // Snapshots: each holds the mesh its values belong to, and the run spans three meshes.
    std::map<const Mesh*, std::size_t> meshes;
    for (const auto& snapshot : driver->history()) {
        ASSERT_TRUE(snapshot->mesh);
        EXPECT_EQ(snapshot->radiosity.size(), snapshot->mesh->size());
        meshes[snapshot->mesh.get()] = snapshot->mesh->size();
    }
    ASSERT_EQ(meshes.size(), 3u);
    std::set<std::size_t> sizes;
    for (const auto& [mesh, size] : meshes) sizes.insert(size);
    EXPECT_EQ(sizes, (std::set<std::size_t>{refinements[0].elements_before, refinements[0].elements_after,
                                            refinements[1].elements_after}));
    EXPECT_EQ(refinements[0].elements_after, refinements[1].elements_before);
    EXPECT_GT(refinements[0].iteration, 0);
    EXPECT_GT(refinements[1].iteration, refinements[0].iteration);

    // Each child's parent is an element of the mesh before, and the children cover their parent
    // exactly: areas per parent sum to the parent's area.
    const Mesh* before = nullptr;
    for (const auto& [mesh, size] : meshes)
        if (size == refinements[1].elements_before) before = mesh;
    ASSERT_NE(before, nullptr);
    const Mesh& after = driver->mesh();
    std::vector<double> covered(before->size(), 0.0);
    for (const Element& e : after.elements) {
        ASSERT_GE(e.parent, 0);
        ASSERT_LT(std::size_t(e.parent), before->size());
        EXPECT_EQ(e.surface, before->elements[std::size_t(e.parent)].surface);
        covered[std::size_t(e.parent)] += e.area;
    }
    for (std::size_t i = 0; i < before->size(); ++i)
        EXPECT_NEAR(covered[i], before->elements[i].area, 1e-12 * before->elements[i].area) << i;
}

TEST(Adaptive, TVerticesAreAnchoredSoGouraudDisplayHasNoCrack) {
    auto driver = solveCornell("adaptive:max_edge=0.2,threshold=0.05,refinements=2");
    const Mesh& mesh = driver->mesh();
    ASSERT_FALSE(mesh.anchors.empty());
    const std::vector<Rgb> radiosity = driver->latest()->radiosity;
    const std::vector<Rgb> at_vertices = vertexAveraged(mesh, radiosity);
    // The coarse element whose edge (a, b) holds the T-vertex: its own reconstruction at the
    // T-vertex must equal the value the fine elements use there.
    std::map<std::pair<int, int>, std::size_t> edge_owner;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const auto& ids = mesh.elements[i].vertex_ids;
        for (std::size_t k = 0; k < ids.size(); ++k) edge_owner[{ids[k], ids[(k + 1) % ids.size()]}] = i;
    }
    std::size_t checked = 0;
    for (const Anchor& anchor : mesh.anchors) {
        const Vec3 a = mesh.points[std::size_t(anchor.a)], b = mesh.points[std::size_t(anchor.b)];
        const Vec3 m = mesh.points[std::size_t(anchor.point)];
        EXPECT_LT(glm::length(m - ((1 - anchor.t) * a + anchor.t * b)), 1e-12);  // on the edge
        auto owner = edge_owner.find({anchor.a, anchor.b});
        if (owner == edge_owner.end()) owner = edge_owner.find({anchor.b, anchor.a});
        if (owner == edge_owner.end()) continue;  // a finer anchor on a half edge
        const Rgb coarse_side = interpolateInElement(mesh, long(owner->second), at_vertices, m);
        const Rgb fine_side = at_vertices[std::size_t(anchor.point)];
        EXPECT_LT(glm::length(coarse_side - fine_side), 1e-9 * (1.0 + glm::length(fine_side)));
        ++checked;
    }
    EXPECT_GT(checked, 10u);
}

TEST(Adaptive, WarmStartAfterARefinementTakesFewerIterationsThanACold) {
    auto driver = solveCornell("adaptive:max_edge=0.2,threshold=0.05,refinements=1", "gauss_seidel:tolerance=1e-7");
    ASSERT_EQ(driver->refinements().size(), 1u);
    const long warm = driver->summary().iterations - driver->refinements()[0].iteration;
    // The same solver from B = E on the refined mesh, with its form factors.
    FormFactorMatrix* matrix = driver->builtFormFactors();
    ASSERT_NE(matrix, nullptr);
    RadiositySystem system{driver->mesh(), matrix};
    auto cold_solver = driver->solver().entry->create(driver->solver().params);
    SolverState state;
    cold_solver->init(system, state);
    long cold = 0;
    while (state.residual_norm > 1e-7 && cold < 1000) cold_solver->step(system, state), ++cold;
    EXPECT_GT(warm, 0);
    EXPECT_LT(warm, cold) << "warm " << warm << ", cold " << cold;
}

// A 0.3 m box standing on a 1 m floor under a light, its footprint [0.37, 0.67] x [0.41, 0.71]
// off the start grid (0.25): with the estimate switched off (threshold 1e6) only the contact
// lines (D0) split elements, each round halving the floor elements they cross; with contact=false
// nothing is refined.
Scene boxOnFloor() {
    Scene scene;
    scene.name = "box_on_floor";
    scene.path = "box_on_floor.json";
    scene.surfaces = {{"floor", Rgb(0.5), Rgb(0.0)}, {"box", Rgb(0.5), Rgb(0.0)}, {"light", Rgb(0.0), Rgb(1.0)}};
    scene.polygons.push_back(test::quad({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, 0));                // floor, facing +y
    const Vec3 o(0.37, 0.0, 0.41);
    const double s = 0.3;
    scene.polygons.push_back(test::quad(o, {s, 0, 0}, {0, s, 0}, 1));                       // z = 0.41, facing -z
    scene.polygons.push_back(test::quad(o + Vec3(0, 0, s), {0, s, 0}, {s, 0, 0}, 1));       // z = 0.71, facing +z
    scene.polygons.push_back(test::quad(o, {0, s, 0}, {0, 0, s}, 1));                       // x = 0.37, facing -x
    scene.polygons.push_back(test::quad(o + Vec3(s, 0, 0), {0, 0, s}, {0, s, 0}, 1));       // x = 0.67, facing +x
    scene.polygons.push_back(test::quad(o + Vec3(0, s, 0), {0, 0, s}, {s, 0, 0}, 1));       // top, facing +y
    scene.polygons.push_back(test::quad({0.4, 1.0, 0.4}, {0.2, 0, 0}, {0, 0, 0.2}, 2));     // light, facing -y
    return scene;
}

TEST(Adaptive, ContactLinesAreRefinedEvenWhereTheEstimateSeesNothing) {
    const std::string start = "adaptive:max_edge=0.25,min_edge=0.01,threshold=1e6,refinements=2";
    auto driver = test::makeDriver(boxOnFloor(), start, "hemicube:resolution=64", "gauss_seidel");
    driver->solve();
    ASSERT_EQ(driver->refinements().size(), 2u);
    const Mesh& mesh = driver->mesh();
    // Every floor element the footprint's edges run through has been halved twice (edge 0.0625),
    // and the floor elements away from them are the start mesh's (0.25).
    std::size_t crossed = 0, whole = 0;
    for (const Element& e : mesh.elements) {
        if (e.polygon != 0) continue;
        double x0 = 1e9, x1 = -1e9, z0 = 1e9, z1 = -1e9;
        for (int v : e.vertex_ids) {
            const Vec3& p = mesh.points[std::size_t(v)];
            x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), z0 = std::min(z0, p.z), z1 = std::max(z1, p.z);
        }
        const auto through = [](double a, double b, double line) { return a < line - 1e-9 && line + 1e-9 < b; };
        const auto overlaps = [](double a, double b, double lo, double hi) { return a < hi - 1e-9 && lo + 1e-9 < b; };
        const bool cut = ((through(x0, x1, 0.37) || through(x0, x1, 0.67)) && overlaps(z0, z1, 0.41, 0.71)) ||
                         ((through(z0, z1, 0.41) || through(z0, z1, 0.71)) && overlaps(x0, x1, 0.37, 0.67));
        if (cut) {
            ++crossed;
            EXPECT_NEAR(x1 - x0, 0.0625, 1e-9);
            EXPECT_NEAR(z1 - z0, 0.0625, 1e-9);
        }
        if (std::abs(x1 - x0 - 0.25) < 1e-9) ++whole;
    }
    EXPECT_GT(crossed, 0u);
    EXPECT_GT(whole, 0u);

    auto blind = test::makeDriver(boxOnFloor(), start + ",contact=false", "hemicube:resolution=64", "gauss_seidel");
    blind->solve();
    EXPECT_TRUE(blind->refinements().empty());
}

TEST(Adaptive, ReachesAUniformMeshsErrorWithFewerElements) {
    const Reference reference = readReference(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/reference.json");
    // The shipped form factors (hemicube 128), the study's uniform mesh of 1,287 elements, and an
    // adaptive mesh that starts at twice its edge and may not exceed its element count.
    // Measured: uniform worst 1.01%, mean 0.332%; adaptive (1,250 elements) worst 0.54%, mean 0.326%
    // (the hemicube's reciprocal emitter columns; gathering the light: 1.59%, 0.68% and 0.83%, 0.47%).
    auto uniform = solveCornell("uniform:max_edge=0.05", "gauss_seidel:tolerance=1e-7", "hemicube");
    auto adaptive = solveCornell("adaptive:max_edge=0.1,threshold=0.03,refinements=2,max_elements=1250",
                                 "gauss_seidel:tolerance=1e-7", "hemicube");
    const ErrorReport u = measureError(uniform->mesh(), uniform->latest()->radiosity, reference);
    const ErrorReport a = measureError(adaptive->mesh(), adaptive->latest()->radiosity, reference);
    RecordProperty("uniform", std::to_string(uniform->mesh().size()) + " elements, worst " + std::to_string(u.surface_max));
    RecordProperty("adaptive", std::to_string(adaptive->mesh().size()) + " elements, worst " + std::to_string(a.surface_max));
    EXPECT_LT(adaptive->mesh().size(), uniform->mesh().size());
    EXPECT_LE(a.surface_max, u.surface_max) << "adaptive " << adaptive->mesh().size() << " elements, uniform "
                                            << uniform->mesh().size();
    EXPECT_LE(a.surface_mean, u.surface_mean);
}

}  // namespace
}  // namespace rad
