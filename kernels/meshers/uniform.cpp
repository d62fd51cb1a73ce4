// uniform: a conforming grid on each input polygon, no element edge longer than
// max_edge (scene units). The lecture's uniform meshing (section 4): halving max_edge
// gives 4x the elements and 16x the form factors.
//
//   quadrilateral:  nu x nv bilinear grid of quads, nu = ceil(max(|e0|, |e2|) / max_edge),
//                   nv = ceil(max(|e1|, |e3|) / max_edge) (planar convex quads stay so)
//   triangle:       n^2 triangles on the barycentric grid, n = ceil(longest edge / max_edge)
//   other polygons: a fan of triangles from vertex 0, all with the same n, so the fan's
//                   inner edges conform
// Elements are ordered by input polygon, then row by row (v outer, u inner).
// Parameters: max_edge, the longest edge; max_edge = 0 (the default) lets the scene choose it:
// the smallest edge h whose mesh has at most `elements` elements (N(h), the exact count
// below, never grows with h, so h is found by bisection), so the same command gives about
// as many elements on a scene in metres as on the same scene in millimetres. A scene with
// more polygons than `elements` gets h = sqrt(total area / elements) instead (elements of
// about equal area; polygons smaller than that stay whole).
#include <algorithm>
#include <cmath>

#include "meshers/uniform.h"

#include "core/geometry.h"
#include "meshers/mesh_builder.h"

namespace rad {

double uniformElementCount(const Scene& scene, double h) {
    const auto divisions = [h](double length) { return std::max(1.0, std::ceil(length / h - 1e-9)); };
    double total = 0.0;
    for (const InputPolygon& polygon : scene.polygons) {
        const auto& v = polygon.vertices;
        if (v.size() == 4) {
            total += divisions(std::max(glm::length(v[1] - v[0]), glm::length(v[2] - v[3]))) *
                     divisions(std::max(glm::length(v[3] - v[0]), glm::length(v[2] - v[1])));
            continue;
        }
        double longest = 0.0;
        for (std::size_t k = 0; k < v.size(); ++k) longest = std::max(longest, glm::length(v[(k + 1) % v.size()] - v[k]));
        for (std::size_t k = 2; k < v.size(); ++k) longest = std::max(longest, glm::length(v[k] - v[0]));
        const double n = divisions(longest);
        total += double(v.size() - 2) * n * n;
    }
    return total;
}

namespace {

// The edge for max_edge = 0: the smallest h with N(h) <= elements.
double edgeForTarget(const Scene& scene, double elements) {
    double area = 0.0;
    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const InputPolygon& p : scene.polygons) {
        area += polygonArea(p.vertices);
        for (const Vec3& x : p.vertices) lo = glm::min(lo, x), hi = glm::max(hi, x);
    }
    if (scene.polygons.empty() || !(area > 0.0)) return 1.0;
    const double diameter = glm::length(hi - lo);
    // Every polygon whole already makes too many: elements of about equal area.
    if (uniformElementCount(scene, diameter) > elements) return std::sqrt(area / elements);
    // Bisection (in log h) for the smallest h with N(h) <= elements: N(small) > target >= N(large).
    double small = std::sqrt(area / elements) * 1e-3, large = diameter;
    while (uniformElementCount(scene, small) <= elements) small *= 0.5;
    for (int step = 0; step < 60; ++step) {
        const double mid = std::sqrt(small * large);
        (uniformElementCount(scene, mid) <= elements ? large : small) = mid;
    }
    return large;
}

// (A caller that gives max_edge alone, as the adaptive mesher does, needs no target.)
double elementsTarget(const Params& params) {
    return params.values().count("elements") ? double(params.integer("elements")) : 2000.0;
}

}  // namespace

double uniformMeshEdge(const Scene& scene, const Params& params) {
    const double max_edge = params.real("max_edge");
    return max_edge > 0.0 ? max_edge : edgeForTarget(scene, elementsTarget(params));
}

class UniformMeshing final : public Mesher {
public:
    explicit UniformMeshing(const Params& params) : max_edge_(params.real("max_edge")), elements_(elementsTarget(params)) {}

    Mesh build(const Scene& scene, const RunContext& context) override {
        h_ = edgeFor(scene);
        MeshBuilder builder(scene);
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            const InputPolygon& polygon = scene.polygons[p];
            if (polygon.vertices.size() == 4) quad(builder, polygon, int(p));
            else fan(builder, polygon, int(p));
            context.throwIfCancelled();
        }
        return builder.finish();
    }

    // Exactly the elements build() makes (less any degenerate sliver it drops), counted in
    // double so that an absurd max_edge cannot overflow: quads nu x nv, triangles n^2 each.
    double predictElements(const Scene& scene) const override { return uniformElementCount(scene, edgeFor(scene)); }

private:
    // The edge the mesh is built with: max_edge, or, for 0, the one the scene's size gives.
    double edgeFor(const Scene& scene) const { return max_edge_ > 0.0 ? max_edge_ : edgeForTarget(scene, elements_); }

    int divisions(double length) const { return std::max(1, int(std::ceil(length / h_ - 1e-9))); }

    void quad(MeshBuilder& builder, const InputPolygon& polygon, int index) const {
        const auto& v = polygon.vertices;
        const int nu = divisions(std::max(glm::length(v[1] - v[0]), glm::length(v[2] - v[3])));
        const int nv = divisions(std::max(glm::length(v[3] - v[0]), glm::length(v[2] - v[1])));
        auto at = [&](int iu, int iv) {  // bilinear P(u, v)
            const double u = double(iu) / nu, w = double(iv) / nv;
            const Vec3 position = (1 - u) * (1 - w) * v[0] + u * (1 - w) * v[1] + u * w * v[2] + (1 - u) * w * v[3];
            return builder.point(index, position);
        };
        for (int iv = 0; iv < nv; ++iv)
            for (int iu = 0; iu < nu; ++iu)
                builder.element({at(iu, iv), at(iu + 1, iv), at(iu + 1, iv + 1), at(iu, iv + 1)}, index);
    }

    void fan(MeshBuilder& builder, const InputPolygon& polygon, int index) const {
        const auto& v = polygon.vertices;
        double longest = 0.0;
        for (std::size_t k = 0; k < v.size(); ++k) longest = std::max(longest, glm::length(v[(k + 1) % v.size()] - v[k]));
        for (std::size_t k = 2; k < v.size(); ++k) longest = std::max(longest, glm::length(v[k] - v[0]));
        const int n = divisions(longest);
        for (std::size_t k = 1; k + 1 < v.size(); ++k) triangle(builder, v[0], v[k], v[k + 1], n, index);
    }

    // Barycentric grid: point (a, b) = A + (B - A) a / n + (C - A) b / n, with a + b <= n.
    static void triangle(MeshBuilder& builder, const Vec3& A, const Vec3& B, const Vec3& C, int n,
                         int index) {
        auto at = [&](int a, int b) { return builder.point(index, A + (B - A) * (double(a) / n) + (C - A) * (double(b) / n)); };
        for (int b = 0; b < n; ++b) {
            for (int a = 0; a + b < n; ++a) {
                builder.element({at(a, b), at(a + 1, b), at(a, b + 1)}, index);                       // upright
                if (a + b + 1 < n) builder.element({at(a + 1, b), at(a + 1, b + 1), at(a, b + 1)}, index);  // inverted
            }
        }
    }

    double max_edge_;
    double elements_;
    double h_ = 0.0;  // the edge of the mesh being built
};

}  // namespace rad

RAD_REGISTER_MESHER(rad::UniformMeshing, "uniform", "conforming grid per polygon, edges at most max_edge",
                    {rad::ParamSpec::real("max_edge", 0.0, 0.0, 1e12,
                                          "longest element edge, scene units; 0: from the scene's size and elements"),
                     rad::ParamSpec::integer("elements", 2000, 1, 1000000000,
                                             "with max_edge=0: the most elements the chosen edge may give")})
