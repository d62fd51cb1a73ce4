// The discontinuity mesher (meshers/discontinuity.cpp) and its geometry (shadow_boundaries,
// polygon_split): on a square light over a square blocker over a floor the boundaries are the
// closed-form umbra and penumbra lines (similar triangles); on the Cornell box the blocks'
// footprints (D0) are there; no element straddles a boundary; the elements tile the polygons;
// and the accuracy against the Cornell box's reference, beside uniform meshing; its T-vertices are anchored.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "accuracy/error_measure.h"
#include "core/geometry.h"
#include "io/output.h"
#include "meshers/polygon_split.h"
#include "meshers/shadow_boundaries.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

using namespace rad;

namespace {

// The square shadow (scenes/square_shadow/square_shadow.json): a unit-square light at y = 2
// facing down, a two-sided 0.6 x 0.6 blocker at y = 1, a 3 x 3 floor at y = 0 facing up.
Scene squareShadow() {
    Scene scene;
    scene.name = "square_shadow";
    scene.path = "square_shadow.json";
    scene.surfaces = {{"emitter", Rgb(0.0), Rgb(1.0)}, {"blocker", Rgb(0.0), Rgb(0.0)}, {"floor", Rgb(0.5), Rgb(0.0)}};
    scene.polygons.push_back(test::quad({-0.5, 2, -0.5}, {1, 0, 0}, {0, 0, 1}, 0));     // faces -y
    scene.polygons.push_back(test::quad({-0.3, 1, -0.3}, {0, 0, 0.6}, {0.6, 0, 0}, 1));  // faces +y
    scene.polygons.push_back(test::quad({-0.3, 1, -0.3}, {0.6, 0, 0}, {0, 0, 0.6}, 1));  // faces -y
    scene.polygons.push_back(test::quad({-1.5, 0, -1.5}, {0, 0, 3}, {3, 0, 0}, 2));      // faces +y
    return scene;
}

Mesh meshWith(const Scene& scene, const std::string& spec) {
    const auto choice = chooseKernel<Mesher>(spec, "test");
    return choice.entry->create(choice.params)->build(scene, RunContext{});
}

bool sameSegment(const std::array<Vec3, 2>& s, const Vec3& a, const Vec3& b, double tolerance) {
    return (glm::length(s[0] - a) <= tolerance && glm::length(s[1] - b) <= tolerance) ||
           (glm::length(s[0] - b) <= tolerance && glm::length(s[1] - a) <= tolerance);
}

double distanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const double t = std::clamp(glm::dot(p - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
    return glm::length(a + t * (b - a) - p);
}

// Does the boundary segment ab pass through the element's interior with the element's corners
// on both sides of its line (by more than `slack`)? Computed here from scratch: the chord of the
// segment's line inside the convex element, as an interval of the segment's parameter.
bool straddles(const std::vector<Vec3>& element, const Vec3& normal, const Vec3& a, const Vec3& b, double slack) {
    // Only segments in the element's plane.
    if (std::abs(glm::dot(normal, a - element[0])) > 1e-9 || std::abs(glm::dot(normal, b - element[0])) > 1e-9) return false;
    const Vec3 side = glm::normalize(glm::cross(normal, b - a));
    double lo = INFINITY, hi = -INFINITY;
    for (const Vec3& v : element) {
        lo = std::min(lo, glm::dot(side, v - a));
        hi = std::max(hi, glm::dot(side, v - a));
    }
    if (lo >= -slack || hi <= slack) return false;  // all corners on one side
    // The line crosses the element: where along ab? Points p(t) = a + t (b - a) inside every edge.
    double t0 = -INFINITY, t1 = INFINITY;
    for (std::size_t k = 0; k < element.size(); ++k) {
        const Vec3 p = element[k], q = element[(k + 1) % element.size()];
        const Vec3 inward = glm::cross(normal, q - p);
        const double at_a = glm::dot(inward, a - p), rate = glm::dot(inward, b - a);
        if (std::abs(rate) < 1e-300) {
            if (at_a < 0) return false;
            continue;
        }
        const double t = -at_a / rate;
        if (rate > 0) t0 = std::max(t0, t);
        else t1 = std::min(t1, t);
    }
    const double from = std::max(t0, 0.0), to = std::min(t1, 1.0);
    return (to - from) * glm::length(b - a) > slack;
}

// Elements of `mesh` that straddle one of its boundaries.
std::size_t straddlingElements(const Mesh& mesh, double slack) {
    std::size_t bad = 0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const auto element = mesh.polygon(i);
        for (const auto& s : mesh.boundaries)
            if (straddles(element, mesh.elements[i].normal, s[0], s[1], slack)) {
                ++bad;
                break;
            }
    }
    return bad;
}

void expectAreasAddUp(const Scene& scene, const Mesh& mesh) {
    std::vector<double> area(scene.polygons.size(), 0.0);
    for (const Element& e : mesh.elements) area[std::size_t(e.polygon)] += e.area;
    for (std::size_t p = 0; p < scene.polygons.size(); ++p)
        EXPECT_NEAR(area[p], polygonArea(scene.polygons[p].vertices), 1e-12) << "polygon " << p;
}

}  // namespace

TEST(PolygonSplit, CutsASquareAndKeepsVerticesOnTheLine) {
    const std::vector<Vec3> square{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    const Vec3 n(0, 0, 1);
    const PolygonSplit half = splitConvexPolygon(square, n, {0.25, -1, 0}, {0.25, 2, 0}, 1e-10);
    ASSERT_TRUE(half.split);
    EXPECT_NEAR(polygonArea(half.left), 0.25, 1e-15);   // x < 0.25: left of the upward line
    EXPECT_NEAR(polygonArea(half.right), 0.75, 1e-15);
    // The diagonal runs through two corners: two triangles, no new vertex.
    const PolygonSplit diagonal = splitConvexPolygon(square, n, {0, 0, 0}, {1, 1, 0}, 1e-10);
    ASSERT_TRUE(diagonal.split);
    EXPECT_EQ(diagonal.left.size(), 3u);
    EXPECT_EQ(diagonal.right.size(), 3u);
    // Along an edge, or outside: no cut.
    EXPECT_FALSE(splitConvexPolygon(square, n, {0, 0, 0}, {1, 0, 0}, 1e-10).split);
    EXPECT_FALSE(segmentCrossesInterior(square, n, {0, 0, 0}, {1, 0, 0}, 1e-10));
    EXPECT_FALSE(segmentCrossesInterior(square, n, {2, 0, 0}, {2, 1, 0}, 1e-10));
    // A segment ending inside still cuts across the whole piece it enters.
    const auto pieces = splitAlongSegments(square, n, {{Vec3(0.5, -1, 0), Vec3(0.5, 0.5, 0)}, {Vec3(-1, 0.75, 0), Vec3(0.2, 0.75, 0)}}, 1e-10);
    ASSERT_EQ(pieces.size(), 3u);  // x = 0.5 cuts the square; y = 0.75 cuts only the left half
    double total = 0;
    for (const auto& p : pieces) total += polygonArea(p);
    EXPECT_NEAR(total, 1.0, 1e-15);
}

TEST(ShadowBoundaries, EdgeNeighboursWeldTheCornellBlocks) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const auto neighbours = edgeNeighbours(scene, 1e-9);
    for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
        if (scene.surfaces[std::size_t(scene.polygons[p].surface)].name != "short_block") continue;
        const auto& v = scene.polygons[p].vertices;
        for (std::size_t k = 0; k < v.size(); ++k) {
            const bool on_floor = v[k].y == 0.0 && v[(k + 1) % v.size()].y == 0.0;
            // A block has no bottom face: its footprint edges have no neighbour, the others one.
            EXPECT_EQ(neighbours[p][k].size(), on_floor ? 0u : 1u) << "polygon " << p << " edge " << k;
        }
    }
}

// The closed form. Seen from an emitter vertex v (height 2), a blocker point e (height 1)
// shadows the floor point P = v + 2 (e - v) = 2 e - v (similar triangles: the floor is twice
// as far from v as the blocker). EV: the blocker's 4 edges from the 4 emitter vertices. VE:
// the emitter's 4 edges through the 4 blocker corners w, P = w + (1 / (1 - 2)) (x - w) = 2 w - x.
// The umbra is |x|, |z| <= 0.1 (0.3 - (0.5 - 0.3)), the penumbra's outer edge |x|, |z| = 1.1.
TEST(DiscontinuityMesher, SquareShadowBoundariesAreTheClosedForm) {
    const Scene scene = squareShadow();
    const Mesh mesh = meshWith(scene, "discontinuity:max_edge=0.25");
    const std::vector<Vec3>& light = scene.polygons[0].vertices;
    const std::vector<Vec3>& blocker = scene.polygons[1].vertices;
    std::vector<std::array<Vec3, 2>> expected;
    for (const Vec3& v : light)
        for (std::size_t k = 0; k < 4; ++k) expected.push_back({2.0 * blocker[k] - v, 2.0 * blocker[(k + 1) % 4] - v});
    for (const Vec3& w : blocker)
        for (std::size_t k = 0; k < 4; ++k) expected.push_back({2.0 * w - light[k], 2.0 * w - light[(k + 1) % 4]});
    for (const auto& e : expected) {
        std::size_t found = 0;
        for (const auto& s : mesh.boundaries) found += sameSegment(s, e[0], e[1], 1e-6);
        EXPECT_EQ(found, 1u) << "expected boundary (" << e[0].x << ", " << e[0].z << ") - (" << e[1].x << ", " << e[1].z << ")";
    }
    EXPECT_EQ(mesh.boundaries.size(), expected.size());  // nothing else: no D0, nothing on the light or blocker
    for (const auto& s : mesh.boundaries) {
        EXPECT_NEAR(s[0].y, 0.0, 1e-12);
        EXPECT_NEAR(s[1].y, 0.0, 1e-12);
    }
    // The umbra square and the penumbra's outer square are covered by the boundaries.
    for (double half : {0.1, 1.1})
        for (int k = 0; k <= 40; ++k) {
            const double t = -half + 2.0 * half * k / 40.0;
            for (const Vec3& p : {Vec3(-half, 0, t), Vec3(half, 0, t), Vec3(t, 0, -half), Vec3(t, 0, half)}) {
                double nearest = INFINITY;
                for (const auto& s : mesh.boundaries) nearest = std::min(nearest, distanceToSegment(p, s[0], s[1]));
                EXPECT_LT(nearest, 1e-6) << "square " << half << " at (" << p.x << ", " << p.z << ")";
            }
        }
    EXPECT_EQ(straddlingElements(mesh, 1e-9), 0u);
    expectAreasAddUp(scene, mesh);
    // The same scene with uniform meshing straddles them (the check is not vacuous).
    Mesh uniform = meshWith(scene, "uniform:max_edge=0.25");
    uniform.boundaries = mesh.boundaries;
    EXPECT_GT(straddlingElements(uniform, 1e-9), 0u);
}

TEST(DiscontinuityMesher, SquareShadowSceneFileIsTheSceneBuiltHere) {
    const Scene file = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/square_shadow/square_shadow.json");
    const Scene here = squareShadow();
    ASSERT_EQ(file.polygons.size(), here.polygons.size());
    for (std::size_t p = 0; p < here.polygons.size(); ++p) {
        EXPECT_EQ(file.polygons[p].surface, here.polygons[p].surface);
        EXPECT_NEAR(polygonArea(file.polygons[p].vertices), polygonArea(here.polygons[p].vertices), 1e-12);
        EXPECT_NEAR(glm::dot(polygonUnitNormal(file.polygons[p].vertices), polygonUnitNormal(here.polygons[p].vertices)), 1.0, 1e-12);
        EXPECT_NEAR(glm::length(polygonCentroid(file.polygons[p].vertices) - polygonCentroid(here.polygons[p].vertices)), 0.0, 1e-12);
    }
    const Mesh a = meshWith(file, "discontinuity:max_edge=0.25"), b = meshWith(here, "discontinuity:max_edge=0.25");
    EXPECT_EQ(a.boundaries.size(), b.boundaries.size());
}

TEST(DiscontinuityMesher, CornellBoxFootprintsNoStraddlingAreasAddUp) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    for (const std::string spec : {"discontinuity:max_edge=0.05", "discontinuity:max_edge=0.05,order=cut_then_grid"}) {
    SCOPED_TRACE(spec);
    const Mesh mesh = meshWith(scene, spec);
    // D0: every footprint edge of both blocks (their side faces' edges on the floor, y = 0).
    std::size_t footprint_edges = 0;
    for (const InputPolygon& p : scene.polygons) {
        const std::string& name = scene.surfaces[std::size_t(p.surface)].name;
        if (name != "short_block" && name != "tall_block") continue;
        for (std::size_t k = 0; k < p.vertices.size(); ++k) {
            const Vec3 a = p.vertices[k], b = p.vertices[(k + 1) % p.vertices.size()];
            if (a.y != 0.0 || b.y != 0.0) continue;
            ++footprint_edges;
            std::size_t found = 0;
            for (const auto& s : mesh.boundaries) found += sameSegment(s, a, b, 1e-9);
            EXPECT_EQ(found, 1u) << name << " footprint edge (" << a.x << ", " << a.z << ") - (" << b.x << ", " << b.z << ")";
        }
    }
    EXPECT_EQ(footprint_edges, 8u);
    EXPECT_EQ(straddlingElements(mesh, 1e-9), 0u);
    expectAreasAddUp(scene, mesh);
    const auto choice = chooseKernel<Mesher>(spec, "test");
    EXPECT_EQ(choice.entry->create(choice.params)->predictElements(scene), double(mesh.size()));
    std::printf("Cornell box, %s: %zu boundary segments, %zu elements (uniform: %zu)\n", spec.c_str(),
                mesh.boundaries.size(), mesh.size(), meshWith(scene, "uniform:max_edge=0.05").size());
    }
}

namespace {
struct Accuracy {
    std::size_t elements = 0;
    ErrorReport report;
    double blocks = 0.0;  // worst surface error of the two blocks
};

Accuracy cornellAccuracy(const std::string& mesher) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const Reference reference = readReference(defaultReferencePath(scene));
    auto driver = test::makeDriver(scene, mesher, "hemicube:resolution=128", "southwell:tolerance=1e-6");
    driver->solve();
    Accuracy out;
    out.elements = driver->mesh().size();
    out.report = measureError(driver->mesh(), driver->latest()->radiosity, reference);
    for (const SurfaceError& s : out.report.surfaces)
        if (s.name == "short_block" || s.name == "tall_block") out.blocks = std::max(out.blocks, s.worst_channel);
    std::printf("%-34s %6zu elements: worst surface %5.2f%% (%s), blocks %5.2f%%, probes smooth L1 %5.2f%% Linf %5.1f%%, flat L1 %5.2f%%\n",
                mesher.c_str(), out.elements, 100 * out.report.surface_max, out.report.worst_surface.c_str(), 100 * out.blocks,
                100 * out.report.probe_smooth_l1, 100 * out.report.probe_smooth_linf, 100 * out.report.probe_flat_l1);
    return out;
}
}  // namespace

// Measured, hemicube 128 + Southwell to 1e-6, against scenes/cornell_box/reference.json (the
// figures are printed; see the report of issue 12 for them).
TEST(DiscontinuityMesher, CornellAccuracyAgainstUniform) {
    const Accuracy uniform = cornellAccuracy("uniform:max_edge=0.05");
    const Accuracy disc = cornellAccuracy("discontinuity:max_edge=0.05");
    const Accuracy pieces = cornellAccuracy("discontinuity:max_edge=0.05,order=cut_then_grid");
    // Uniform at about discontinuity's element count: the max_edge whose predicted count is closest.
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    double lo = 0.01, hi = 0.05;
    for (int k = 0; k < 30; ++k) {
        const double mid = 0.5 * (lo + hi);
        const auto choice = chooseKernel<Mesher>("uniform:max_edge=" + test::num(mid), "test");
        (choice.entry->create(choice.params)->predictElements(scene) > double(disc.elements) ? lo : hi) = mid;
    }
    const Accuracy similar = cornellAccuracy("uniform:max_edge=" + test::num(hi));
    EXPECT_LT(disc.blocks, uniform.blocks) << "the blocks' worst surface error, same max_edge";
    EXPECT_LT(pieces.blocks, uniform.blocks) << "the blocks' worst surface error, same max_edge";
    EXPECT_LT(disc.blocks, similar.blocks) << "the blocks' worst surface error, about as many elements";
}

namespace rad {
namespace {

// The blocks' footprint edges on the Cornell box's floor (y = 0): its D0 boundaries.
std::vector<std::array<Vec3, 2>> footprints(const Scene& scene) {
    std::vector<std::array<Vec3, 2>> out;
    for (const InputPolygon& p : scene.polygons) {
        const std::string& name = scene.surfaces[std::size_t(p.surface)].name;
        if (name != "short_block" && name != "tall_block") continue;
        for (std::size_t k = 0; k < p.vertices.size(); ++k) {
            const Vec3 a = p.vertices[k], b = p.vertices[(k + 1) % p.vertices.size()];
            if (a.y == 0.0 && b.y == 0.0) out.push_back({a, b});
        }
    }
    return out;
}

// Whether the segment (a, b) lies on the line of one of `lines` (within 1e-8).
bool onLineOf(const std::vector<std::array<Vec3, 2>>& lines, const Vec3& a, const Vec3& b) {
    for (const auto& s : lines) {
        auto off = [&](const Vec3& x) {
            const double t = glm::dot(x - s[0], s[1] - s[0]) / glm::dot(s[1] - s[0], s[1] - s[0]);
            return glm::length(s[0] + t * (s[1] - s[0]) - x);
        };
        if (off(a) < 1e-8 && off(b) < 1e-8) return true;
    }
    return false;
}

// Every point of a surface strictly inside an edge of another element of that surface (not at
// one of its corners), found by brute force over every element, with the edge it lies on. Edges
// on a D0 boundary are left out: the other side's points are its own (B jumps there).
std::vector<std::pair<int, std::array<int, 2>>> tVerticesByBruteForce(const Mesh& mesh, double eps,
                                                                       const std::vector<std::array<Vec3, 2>>& d0) {
    std::vector<std::pair<int, std::array<int, 2>>> out;
    std::vector<int> surface_of(mesh.points.size(), -1);
    for (const Element& e : mesh.elements)
        for (int v : e.vertex_ids) surface_of[std::size_t(v)] = e.surface;
    for (std::size_t id = 0; id < mesh.points.size(); ++id) {
        if (surface_of[id] < 0) continue;
        const Vec3& x = mesh.points[id];
        for (const Element& e : mesh.elements) {
            if (e.surface != surface_of[id]) continue;
            bool corner = false;
            for (int v : e.vertex_ids) corner = corner || glm::length(mesh.points[std::size_t(v)] - x) <= eps;
            if (corner) continue;
            for (std::size_t k = 0; k < e.vertex_ids.size(); ++k) {
                const int a = e.vertex_ids[k], b = e.vertex_ids[(k + 1) % e.vertex_ids.size()];
                const Vec3 &pa = mesh.points[std::size_t(a)], &pb = mesh.points[std::size_t(b)];
                const double t = glm::dot(x - pa, pb - pa) / glm::dot(pb - pa, pb - pa);
                if (t > 1e-9 && t < 1.0 - 1e-9 && glm::length(pa + t * (pb - pa) - x) <= eps && !onLineOf(d0, pa, pb))
                    out.push_back({int(id), {a, b}});
            }
        }
    }
    return out;
}

// Issue 12: the cut cells' corners that lie inside their uncut neighbours' edges are anchored
// (Mesh::anchors), so vertex-interpolated display has no crack: every T-vertex the brute force
// finds is anchored, each anchor's point is where its t says on its edge, an anchored edge end is
// placed before the points on that edge, and no anchor ties a point to the other side of a block's
// footprint (D0), whose points stay apart. Gouraud values (io/output.h's vertexAveraged) at each
// anchored point are then the edge's interpolation: continuous across the T.
TEST(DiscontinuityMesher, TVerticesAreAnchoredOnTheCornellBox) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    for (const std::string spec : {"discontinuity:max_edge=0.05", "discontinuity:max_edge=0.05,order=cut_then_grid"}) {
        SCOPED_TRACE(spec);
        const Mesh mesh = meshWith(scene, spec);
        const double eps = 1e-9 * 0.56;  // the conformance check's, 1e-9 of the box's size
        const auto d0 = footprints(scene);
        const auto t_vertices = tVerticesByBruteForce(mesh, eps, d0);
        std::printf("%s: %zu elements, %zu points on a neighbour's edge, %zu anchors\n", spec.c_str(), mesh.size(),
                    t_vertices.size(), mesh.anchors.size());
        EXPECT_GT(t_vertices.size(), 10u);  // the cuts make T-vertices: the test tests something
        std::vector<int> anchored_at(mesh.points.size(), -1);
        for (std::size_t k = 0; k < mesh.anchors.size(); ++k) {
            const Anchor& a = mesh.anchors[k];
            EXPECT_EQ(anchored_at[std::size_t(a.point)], -1) << "point " << a.point << " anchored twice";
            anchored_at[std::size_t(a.point)] = int(k);
            const Vec3 on_edge = (1.0 - a.t) * mesh.points[std::size_t(a.a)] + a.t * mesh.points[std::size_t(a.b)];
            EXPECT_LT(glm::length(on_edge - mesh.points[std::size_t(a.point)]), 1e-8) << "anchor " << k;
            EXPECT_GT(a.t, 0.0);
            EXPECT_LT(a.t, 1.0);
        }
        for (const auto& [point, edge] : t_vertices) EXPECT_GE(anchored_at[std::size_t(point)], 0) << "point " << point;
        for (std::size_t k = 0; k < mesh.anchors.size(); ++k)
            for (int end : {mesh.anchors[k].a, mesh.anchors[k].b})
                EXPECT_LT(anchored_at[std::size_t(end)], int(k)) << "anchor " << k << ": its edge's end " << end << " is placed later";
        // Not across D0: the lit and the shadowed floor at a footprint keep their own values.
        for (const Anchor& a : mesh.anchors)
            EXPECT_FALSE(onLineOf(d0, mesh.points[std::size_t(a.a)], mesh.points[std::size_t(a.b)]))
                << "point " << a.point << " is anchored to an edge on a block's footprint";
        // Gouraud: a radiosity that varies from element to element, averaged to the vertices.
        std::vector<Rgb> per_element(mesh.size());
        for (std::size_t i = 0; i < mesh.size(); ++i) per_element[i] = Rgb(1.0 + std::sin(double(i)), 2.0, 0.5 * double(i % 7));
        const std::vector<Rgb> vertex = vertexAveraged(mesh, per_element);
        for (const Anchor& a : mesh.anchors)
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(vertex[std::size_t(a.point)][c], (1.0 - a.t) * vertex[std::size_t(a.a)][c] + a.t * vertex[std::size_t(a.b)][c],
                            1e-12);
    }
}

}  // namespace
}  // namespace rad
