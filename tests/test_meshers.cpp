// Conformance of every registered mesher: elements cover each input polygon exactly
// (areas add up), lie in its plane facing its way, are convex, come in input-polygon
// order, and, for the uniform mesher, respect max_edge and conform (no T-junctions
// inside a polygon).
#include <gtest/gtest.h>

#include <map>

#include "core/geometry.h"
#include "meshers/mesh_builder.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

Scene mixedScene() {
    // A box, plus a triangle and a convex pentagon floating inside.
    Scene scene = test::boxRoom(0.5, 1.0, 0.0, Vec3(2.0, 1.0, 1.0));
    InputPolygon tri;
    tri.vertices = {{0.5, 0.5, 0.5}, {1.2, 0.5, 0.5}, {0.7, 0.9, 0.6}};
    tri.surface = 1;
    scene.polygons.push_back(tri);
    InputPolygon penta;
    for (int k = 0; k < 5; ++k) {
        const double a = 2.0 * M_PI * k / 5.0;
        penta.vertices.push_back({1.4 + 0.2 * std::cos(a), 0.3, 0.5 - 0.2 * std::sin(a)});  // faces -y
    }
    penta.surface = 2;
    scene.polygons.push_back(penta);
    return scene;
}

class EveryMesher : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryMesher, ElementsTileEachPolygonInOrder) {
    const Scene scene = mixedScene();
    auto mesher = registry<Mesher>().get(GetParam(), "test").create(
        resolveParams(registry<Mesher>().get(GetParam(), "test").params, {GetParam(), {}}, "test"));
    const Mesh mesh = mesher->build(scene, RunContext{});
    std::vector<double> area(scene.polygons.size(), 0.0);
    int last_polygon = 0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        ASSERT_GE(e.polygon, last_polygon) << "elements must be ordered by input polygon";
        last_polygon = e.polygon;
        const auto& source = scene.polygons[std::size_t(e.polygon)];
        area[std::size_t(e.polygon)] += e.area;
        const Vec3 n = polygonUnitNormal(source.vertices);
        EXPECT_NEAR(glm::dot(e.normal, n), 1.0, 1e-12);
        EXPECT_NEAR(glm::dot(polygonUnitNormal(mesh.polygon(i)), n), 1.0, 1e-9) << "element " << i << " faces the other way";
        for (const Vec3& v : mesh.polygon(i)) EXPECT_NEAR(glm::dot(v - source.vertices[0], n), 0.0, 1e-12);
        EXPECT_TRUE(isConvex(mesh.polygon(i)));
        EXPECT_EQ(e.surface, source.surface);
        EXPECT_EQ(e.reflectance, scene.surfaces[std::size_t(e.surface)].reflectance);
        EXPECT_EQ(e.emission, scene.surfaces[std::size_t(e.surface)].emitted_radiosity);
        EXPECT_NEAR(polygonArea(mesh.polygon(i)), e.area, 1e-14);
    }
    for (std::size_t p = 0; p < scene.polygons.size(); ++p)
        EXPECT_NEAR(area[p], polygonArea(scene.polygons[p].vertices), 1e-12) << "polygon " << p;
}

INSTANTIATE_TEST_SUITE_P(Registered, EveryMesher, ::testing::ValuesIn(registry<Mesher>().names()));

TEST(UniformMesher, RespectsMaxEdgeAndConforms) {
    const Scene scene = mixedScene();
    for (double max_edge : {0.5, 0.13, 0.05}) {
        auto mesher = registry<Mesher>().get("uniform", "t").create(
            chooseKernel<Mesher>("uniform:max_edge=" + std::to_string(max_edge), "t").params);
        const Mesh mesh = mesher->build(scene, RunContext{});
        // Each edge inside a polygon is shared by exactly two elements, facing opposite ways.
        std::map<std::pair<int, int>, int> directed;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const auto& ids = mesh.elements[i].vertex_ids;
            for (std::size_t k = 0; k < ids.size(); ++k) {
                const int a = ids[k], b = ids[(k + 1) % ids.size()];
                EXPECT_LE(glm::length(mesh.points[std::size_t(a)] - mesh.points[std::size_t(b)]), max_edge * (1 + 1e-9));
                ++directed[{a, b}];
            }
        }
        for (const auto& [edge, count] : directed) {
            EXPECT_EQ(count, 1);
            // Boundary edges of an input polygon have no twin; interior ones must.
            (void)edge;
        }
        std::size_t unpaired = 0;
        for (const auto& [edge, count] : directed) unpaired += directed.count({edge.second, edge.first}) == 0;
        // Unpaired edges lie on polygon boundaries only: count boundary subdivisions.
        std::size_t boundary = 0;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const auto& ids = mesh.elements[i].vertex_ids;
            const auto& outline = scene.polygons[std::size_t(mesh.elements[i].polygon)].vertices;
            for (std::size_t k = 0; k < ids.size(); ++k) {
                const Vec3 a = mesh.points[std::size_t(ids[k])], b = mesh.points[std::size_t(ids[(k + 1) % ids.size()])];
                const Vec3 mid = 0.5 * (a + b);
                for (std::size_t e = 0; e < outline.size(); ++e) {
                    const Vec3 p = outline[e], q = outline[(e + 1) % outline.size()];
                    const double t = glm::dot(mid - p, q - p) / glm::dot(q - p, q - p);
                    if (t > 0 && t < 1 && glm::length(p + t * (q - p) - mid) < 1e-12) { ++boundary; break; }
                }
            }
        }
        EXPECT_EQ(unpaired, boundary) << "max_edge " << max_edge;
    }
}

TEST(UniformMesher, QuadGridIsRowByRow) {
    Scene scene = test::boxRoom(0.5, 1.0, 0.0);
    scene.polygons.resize(1);  // the floor: o=(0,0,0), u=+z, v=+x
    auto mesher = registry<Mesher>().get("uniform", "t").create(chooseKernel<Mesher>("uniform:max_edge=0.5", "t").params);
    const Mesh mesh = mesher->build(scene, RunContext{});
    ASSERT_EQ(mesh.size(), 4u);
    EXPECT_NEAR(mesh.elements[0].centroid.z, 0.25, 1e-12);
    EXPECT_NEAR(mesh.elements[1].centroid.z, 0.75, 1e-12);
    EXPECT_NEAR(mesh.elements[2].centroid.x, 0.75, 1e-12);
}

}  // namespace
}  // namespace rad

namespace rad {
namespace {
// A mesher's prediction (what the memory guard checks before meshing) is the count it builds.
TEST(Meshers, PredictedElementsAreTheElementsBuilt) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    for (const char* spec : {"none", "uniform:max_edge=0.2", "uniform:max_edge=0.05", "uniform:max_edge=0.0275"}) {
        const auto choice = chooseKernel<Mesher>(spec, "test");
        const auto mesher = choice.entry->create(choice.params);
        EXPECT_EQ(mesher->predictElements(scene), double(mesher->build(scene, RunContext{}).size())) << spec;
    }
}
}  // namespace
}  // namespace rad
