// The mesher conformance properties (conformance/mesher_checks.h). Areas, planes and normals
// are computed here from the vertices (Newell's formula), not read from the mesher's fields.
#include "conformance/mesher_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/driver.h"

namespace rad::conformance {
namespace {

// Newell's vector: twice the area times the unit normal of a planar polygon,
// sum_k v_k x v_(k+1).
Vec3 newell(const std::vector<Vec3>& p) {
    Vec3 n(0.0);
    for (std::size_t k = 0; k < p.size(); ++k) n += glm::cross(p[k], p[(k + 1) % p.size()]);
    return n;
}
double area(const std::vector<Vec3>& p) { return 0.5 * glm::length(newell(p)); }

InputPolygon polygon(std::vector<Vec3> vertices, int surface) {
    InputPolygon p;
    p.vertices = std::move(vertices);
    p.surface = surface;
    p.where = {"check", 0};
    return p;
}

// The closed box [0,1]x[0,2]x[0,3], faces inward; the floor emits.
Scene box() {
    Scene scene;
    scene.name = "check_box";
    scene.path = "check_box (built by the check)";
    const char* names[] = {"floor", "ceiling", "wall_x0", "wall_x1", "wall_z0", "wall_z1"};
    for (int s = 0; s < 6; ++s) scene.surfaces.push_back({names[s], Rgb(0.5), Rgb(s == 0 ? 1.0 : 0.0)});
    const double X = 1, Y = 2, Z = 3;
    auto quad = [](Vec3 o, Vec3 u, Vec3 v) { return std::vector<Vec3>{o, o + u, o + u + v, o + v}; };
    scene.polygons.push_back(polygon(quad({0, 0, 0}, {0, 0, Z}, {X, 0, 0}), 0));
    scene.polygons.push_back(polygon(quad({0, Y, 0}, {X, 0, 0}, {0, 0, Z}), 1));
    scene.polygons.push_back(polygon(quad({0, 0, 0}, {0, Y, 0}, {0, 0, Z}), 2));
    scene.polygons.push_back(polygon(quad({X, 0, 0}, {0, 0, Z}, {0, Y, 0}), 3));
    scene.polygons.push_back(polygon(quad({0, 0, 0}, {X, 0, 0}, {0, Y, 0}), 4));
    scene.polygons.push_back(polygon(quad({0, 0, Z}, {0, Y, 0}, {X, 0, 0}), 5));
    return scene;
}

// An open scene of other shapes: a lit floor (2 x 2, facing up) under a small emitter (facing
// down) with a blocker between them (a shadow for meshers that follow the light), a tilted
// triangle, a convex pentagon and a sliver 1 x 0.02.
Scene shapes() {
    Scene scene;
    scene.name = "check_shapes";
    scene.path = "check_shapes (built by the check)";
    scene.surfaces = {{"floor", Rgb(0.6, 0.5, 0.4), Rgb(0.0)},     {"light", Rgb(0.0), Rgb(5.0)},
                      {"blocker", Rgb(0.3), Rgb(0.0)},             {"triangle", Rgb(0.7, 0.2, 0.2), Rgb(0.0)},
                      {"pentagon", Rgb(0.2, 0.7, 0.2), Rgb(0.0)},  {"sliver", Rgb(0.2, 0.2, 0.7), Rgb(0.0)}};
    scene.polygons.push_back(polygon({{-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}}, 0));       // faces +y
    scene.polygons.push_back(polygon({{-0.2, 2, -0.2}, {0.2, 2, -0.2}, {0.2, 2, 0.2}, {-0.2, 2, 0.2}}, 1));  // faces -y
    scene.polygons.push_back(polygon({{-0.3, 1, -0.3}, {0.3, 1, -0.3}, {0.3, 1, 0.3}, {-0.3, 1, 0.3}}, 2));  // faces -y
    scene.polygons.push_back(polygon({{1.5, 0.0, 0.0}, {2.5, 0.3, 0.2}, {1.8, 1.1, 0.9}}, 3));
    std::vector<Vec3> pentagon;
    for (int k = 0; k < 5; ++k) {
        const double a = 2.0 * 3.141592653589793 * k / 5.0;
        pentagon.push_back(Vec3(-2.0 + 0.7 * std::cos(a), 0.5 + 0.7 * std::sin(a), 0.3));  // faces +z
    }
    scene.polygons.push_back(polygon(pentagon, 4));
    scene.polygons.push_back(polygon({{0, 0.5, 2}, {1, 0.6, 2}, {1, 0.62, 2.0}, {0, 0.52, 2}}, 5));
    return scene;
}

const char* kMeaning[] = {
    // valid elements
    "An element is a planar convex polygon with at least three vertices, a positive area, and the surface, polygon, "
    "reflectance and emission of the input polygon it was cut from; a piece of zero area or a stale index breaks it.",
    // area preserved
    "The elements of a polygon tile it: their areas add up to its area, and each element's area field is its own; "
    "a gap or an overlap between pieces, or an area computed for the wrong vertices, breaks it.",
    // inside polygon
    "Every vertex of an element lies in the plane and within the edges of its input polygon; interpolating past the "
    "polygon's corners or mixing up two polygons' vertices breaks it.",
    // orientation
    "Polygons are one-sided and face where their counter-clockwise order points, so every element must keep its "
    "polygon's order (and its normal field agree); listing a piece's corners clockwise turns it away from the light.",
    // conforming
    "Where a vertex of one element lies inside the edge of its neighbour (a T-vertex) the mesh must say so "
    "(Mesh::anchors), or vertex-interpolated display cracks along that edge; splitting an element without its "
    "neighbour, and not recording it, breaks it.",
    // max_edge
    "max_edge is the longest element edge asked for, and halving it should multiply the elements by about four; "
    "rounding the number of pieces down, or ignoring the parameter, breaks it.",
    // deterministic
    "The same scene and parameters must give the same mesh every time; iterating an unordered container or a "
    "parallel loop that appends elements in scheduling order breaks it.",
};
enum Property { kValid, kArea, kInside, kOrientation, kConforming, kMaxEdge, kDeterministic, kCount };
const char* kNames[] = {"valid elements", "area preserved", "inside polygon", "orientation",
                        "conforming", "max_edge", "deterministic"};

class MesherChecker {
public:
    explicit MesherChecker(const std::string& spec) {
        const StageChoice<Mesher> choice = chooseKernel<Mesher>(spec, "check");  // UserError for a bad spec
        entry_ = choice.entry;
        choice_ = parseKernelChoice(spec);
        for (const ParamSpec& p : entry_->params) has_max_edge_ |= p.name == "max_edge";
        report_.stage = "mesher";
        report_.spec = spec;
        for (int p = 0; p < kCount; ++p) report_.properties.push_back({kNames[p], Outcome::Pass, "", kMeaning[p]});
    }

    CheckReport run() {
        struct Case { Scene scene; double max_edge; };
        const Case cases[] = {{box(), 0.35}, {shapes(), 0.3}};
        std::vector<std::size_t> counts;
        for (const Case& c : cases) {
            Mesh mesh;
            if (!build(c.scene, c.max_edge, mesh)) continue;
            counts.push_back(mesh.size());
            checkMesh(c.scene, mesh, c.max_edge);
            Mesh again;
            if (build(c.scene, c.max_edge, again)) deterministic(c.scene, mesh, again);
        }
        if (has_max_edge_) {
            Mesh fine;
            const Case& c = cases[0];
            if (!counts.empty() && build(c.scene, c.max_edge / 2, fine)) {
                const double ratio = double(fine.size()) / double(counts[0]);
                const std::string numbers = format("halving max_edge %.3g -> %.3g took %zu elements to %zu (x%.2f, expected 2 to 8)",
                                                c.max_edge, c.max_edge / 2, counts[0], fine.size(), ratio);
                if (ratio < 2.0 || ratio > 8.0) fail(kMaxEdge, c.scene.name + ": " + numbers);
                else note(kMaxEdge, numbers);
                checkEdges(c.scene, fine, c.max_edge / 2);
            }
        } else {
            skip(kMaxEdge, "the mesher has no max_edge parameter");
        }
        if (counts.empty()) {  // no build returned: nothing was judged
            report_.notRunUnjudged("not judged: no build() returned a mesh (see valid elements)");
            return report_;
        }
        for (PropertyResult& p : report_.properties)
            if (p.outcome == Outcome::Pass && p.numbers.empty()) p.numbers = "held on every element";
        return report_;
    }

private:
    void fail(Property p, const std::string& numbers) {
        PropertyResult& r = report_.properties[std::size_t(p)];
        if (r.outcome == Outcome::Fail) return;  // the first failure is the one told
        r.outcome = Outcome::Fail;
        r.numbers = numbers;
    }
    void note(Property p, const std::string& numbers) {
        PropertyResult& r = report_.properties[std::size_t(p)];
        if (r.outcome != Outcome::Pass) return;
        r.numbers += (r.numbers.empty() ? "" : "; ") + numbers;
    }
    void skip(Property p, const std::string& why) {
        report_.properties[std::size_t(p)].outcome = Outcome::Skip;
        report_.properties[std::size_t(p)].numbers = why;
    }

    bool build(const Scene& scene, double max_edge, Mesh& out) {
        KernelChoice c = choice_;
        if (has_max_edge_) {
            std::erase_if(c.settings, [](const auto& kv) { return kv.first == "max_edge"; });
            char text[32];
            std::snprintf(text, sizeof text, "%.17g", max_edge);
            c.settings.emplace_back("max_edge", text);
        }
        const StageChoice<Mesher> choice = chooseKernel<Mesher>(c.str(), "check");
        try {
            out = choice.entry->create(choice.params)->build(scene, RunContext{});
        } catch (const std::exception& e) {
            fail(kValid, scene.name + ": build() threw: " + e.what());
            return false;
        }
        if (out.surfaces.size() != scene.surfaces.size() || out.polygons.size() != scene.polygons.size()) {
            fail(kValid, format("%s: the mesh has %zu surfaces and %zu polygons, the scene %zu and %zu", scene.name.c_str(),
                             out.surfaces.size(), out.polygons.size(), scene.surfaces.size(), scene.polygons.size()));
            return false;
        }
        return true;
    }

    // The size of a scene, for tolerances of lengths: its bounding box's diagonal.
    static double sceneScale(const Scene& scene) {
        Vec3 lo(1e300), hi(-1e300);
        for (const InputPolygon& p : scene.polygons)
            for (const Vec3& v : p.vertices) lo = glm::min(lo, v), hi = glm::max(hi, v);
        return glm::length(hi - lo);
    }

    void checkMesh(const Scene& scene, const Mesh& mesh, double max_edge) {
        const double L = sceneScale(scene), eps = 1e-9 * L;
        std::vector<double> covered(scene.polygons.size(), 0.0);
        std::size_t elements_with_problems = 0;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const Element& e = mesh.elements[i];
            const std::string where = format("%s element %zu", scene.name.c_str(), i);
            // Valid: vertices, indices, material.
            bool valid = e.vertex_ids.size() >= 3 && e.polygon >= 0 && std::size_t(e.polygon) < scene.polygons.size();
            for (int v : e.vertex_ids) valid = valid && v >= 0 && std::size_t(v) < mesh.points.size();
            if (!valid) {
                fail(kValid, where + format(": %zu vertices, polygon %d (of %zu), or a vertex index out of range",
                                         e.vertex_ids.size(), e.polygon, scene.polygons.size()));
                ++elements_with_problems;
                continue;
            }
            const InputPolygon& input = scene.polygons[std::size_t(e.polygon)];
            const Surface& surface = scene.surfaces[std::size_t(input.surface)];
            const std::vector<Vec3> corners = mesh.polygon(i);
            const double a = area(corners);
            bool finite = std::isfinite(a);
            for (const Vec3& v : corners) finite = finite && std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
            if (!finite || a <= 0.0)
                fail(kValid, where + format(": area %.3g from its vertices", a));
            else if (e.surface != input.surface || e.reflectance != surface.reflectance || e.emission != surface.emitted_radiosity)
                fail(kValid, where + format(": surface %d, rho or E differ from its polygon's (surface %d, %s)", e.surface,
                                         input.surface, surface.name.c_str()));
            covered[std::size_t(e.polygon)] += a;
            // Area field.
            if (std::abs(e.area - a) > 1e-9 * a)
                fail(kArea, where + format(": area field %.12g, its vertices give %.12g", e.area, a));
            // Inside: the polygon's plane and its edges (convex, counter-clockwise about n).
            const Vec3 n = glm::normalize(newell(input.vertices));
            for (const Vec3& v : corners) {
                const double off_plane = std::abs(glm::dot(v - input.vertices[0], n));
                double outside = 0.0;
                for (std::size_t k = 0; k < input.vertices.size(); ++k) {
                    const Vec3& p = input.vertices[k];
                    const Vec3& q = input.vertices[(k + 1) % input.vertices.size()];
                    const Vec3 inward = glm::normalize(glm::cross(n, q - p));
                    outside = std::max(outside, -glm::dot(v - p, inward));  // distance beyond edge pq
                }
                if (off_plane > eps || outside > eps) {
                    fail(kInside, where + format(": vertex (%.6g, %.6g, %.6g) lies %.3g off its polygon's plane and %.3g "
                                              "outside its edges", v.x, v.y, v.z, off_plane, outside));
                    break;
                }
            }
            // Orientation: the element's own normal and its normal field, against its polygon's.
            const double facing = glm::dot(glm::normalize(newell(corners)), n);
            if (facing < 1.0 - 1e-9)
                fail(kOrientation, where + format(": its vertices face %.6f of its polygon's normal (1 = the same way)", facing));
            else if (glm::dot(e.normal, n) < 1.0 - 1e-9)
                fail(kOrientation, where + format(": its normal field (%.4g, %.4g, %.4g) is not its polygon's", e.normal.x,
                                               e.normal.y, e.normal.z));
        }
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            const double expected = area(scene.polygons[p].vertices);
            if (std::abs(covered[p] - expected) > 1e-9 * expected)
                fail(kArea, format("%s polygon %zu (%s): its elements cover %.12g, the polygon is %.12g", scene.name.c_str(), p,
                                scene.surfaces[std::size_t(scene.polygons[p].surface)].name.c_str(), covered[p], expected));
        }
        note(kArea, format("%s: %zu polygons, %zu elements, every polygon covered to 1e-9", scene.name.c_str(),
                        scene.polygons.size(), mesh.size()));
        conforming(scene, mesh, eps);
        if (has_max_edge_) checkEdges(scene, mesh, max_edge);
        (void)elements_with_problems;
    }

    void checkEdges(const Scene& scene, const Mesh& mesh, double max_edge) {
        double longest = 0.0;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const std::vector<Vec3> c = mesh.polygon(i);
            for (std::size_t k = 0; k < c.size(); ++k) longest = std::max(longest, glm::length(c[(k + 1) % c.size()] - c[k]));
        }
        if (longest > max_edge * (1.0 + 1e-9))
            fail(kMaxEdge, format("%s: the longest element edge is %.6g, max_edge %.6g", scene.name.c_str(), longest, max_edge));
        else
            note(kMaxEdge, format("%s: longest edge %.4g <= max_edge %.4g", scene.name.c_str(), longest, max_edge));
    }

    // T-vertices: a point of an element strictly inside an edge of another element of the same
    // surface (and not one of that element's vertices) must be anchored.
    void conforming(const Scene& scene, const Mesh& mesh, double eps) {
        std::vector<bool> anchored(mesh.points.size(), false);
        for (const Anchor& a : mesh.anchors)
            if (a.point >= 0 && std::size_t(a.point) < anchored.size()) anchored[std::size_t(a.point)] = true;
        std::size_t t_vertices = 0, undeclared = 0;
        std::string first;
        for (std::size_t s = 0; s < scene.surfaces.size(); ++s) {
            std::vector<std::size_t> elements;
            std::vector<int> points;
            for (std::size_t i = 0; i < mesh.size(); ++i)
                if (std::size_t(mesh.elements[i].surface) == s) {
                    elements.push_back(i);
                    for (int v : mesh.elements[i].vertex_ids) points.push_back(v);
                }
            std::sort(points.begin(), points.end());
            points.erase(std::unique(points.begin(), points.end()), points.end());
            for (int id : points) {
                const Vec3& x = mesh.points[std::size_t(id)];
                bool is_t = false;
                for (std::size_t i : elements) {
                    const std::vector<Vec3> c = mesh.polygon(i);
                    bool corner = false;
                    for (const Vec3& v : c) corner = corner || glm::length(v - x) <= eps;
                    if (corner) continue;
                    for (std::size_t k = 0; k < c.size() && !is_t; ++k) {
                        const Vec3 a = c[k], b = c[(k + 1) % c.size()];
                        const double t = glm::dot(x - a, b - a) / glm::dot(b - a, b - a);
                        if (t > 1e-9 && t < 1.0 - 1e-9 && glm::length(a + t * (b - a) - x) <= eps) is_t = true;
                    }
                    if (is_t) break;
                }
                if (!is_t) continue;
                ++t_vertices;
                if (!anchored[std::size_t(id)]) {
                    if (!undeclared)
                        first = format("%s: point %d (%.6g, %.6g, %.6g) on surface %s lies inside a neighbour's edge and is "
                                    "not in Mesh::anchors", scene.name.c_str(), id, x.x, x.y, x.z, scene.surfaces[s].name.c_str());
                    ++undeclared;
                }
            }
        }
        if (undeclared)
            fail(kConforming, first + format(" (%zu of %zu T-vertices undeclared)", undeclared, t_vertices));
        else
            note(kConforming, t_vertices ? format("%s: %zu T-vertices, every one declared", scene.name.c_str(), t_vertices)
                                         : format("%s: conforming (no T-vertex)", scene.name.c_str()));
    }

    void deterministic(const Scene& scene, const Mesh& a, const Mesh& b) {
        bool same = a.size() == b.size() && a.points.size() == b.points.size();
        for (std::size_t i = 0; same && i < a.points.size(); ++i) same = a.points[i] == b.points[i];
        for (std::size_t i = 0; same && i < a.size(); ++i)
            same = a.elements[i].vertex_ids == b.elements[i].vertex_ids && a.elements[i].polygon == b.elements[i].polygon;
        if (!same)
            fail(kDeterministic, format("%s: two builds differ (%zu and %zu elements, %zu and %zu points)", scene.name.c_str(),
                                     a.size(), b.size(), a.points.size(), b.points.size()));
        else
            note(kDeterministic, format("%s: two builds identical (%zu elements)", scene.name.c_str(), a.size()));
    }

    const KernelEntry<Mesher>* entry_ = nullptr;
    KernelChoice choice_;
    bool has_max_edge_ = false;
    CheckReport report_;
};

}  // namespace

CheckReport checkMesher(const std::string& spec) { return MesherChecker(spec).run(); }

}  // namespace rad::conformance
