#include "meshers/shadow_boundaries.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/geometry.h"
#include "meshers/polygon_split.h"

namespace rad {
namespace {

double sceneDiameter(const Scene& scene) {
    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const InputPolygon& p : scene.polygons)
        for (const Vec3& v : p.vertices) { lo = glm::min(lo, v); hi = glm::max(hi, v); }
    return scene.polygons.empty() ? 1.0 : std::max(glm::length(hi - lo), 1e-300);
}

bool emits(const Scene& scene, const InputPolygon& polygon) {
    const Rgb& e = scene.surfaces[std::size_t(polygon.surface)].emitted_radiosity;
    return std::max({e.r, e.g, e.b}) > 0.0;
}

// The range of s in [s0, s1] where the affine f(s) = f0 + s (f1 - f0) >= 0; false when empty.
bool keep(double f0, double f1, double& s0, double& s1) {
    if (f0 < 0.0 && f1 < 0.0) return false;
    if (f0 < 0.0) s0 = std::max(s0, f0 / (f0 - f1));
    else if (f1 < 0.0) s1 = std::min(s1, f0 / (f0 - f1));
    return s0 < s1;
}

// What one point sees: how every polygon faces it (+1 front, -1 back, 0 edge-on) and which
// polygon edges are silhouette edges from it.
struct Silhouettes {
    std::vector<int> facing;                 // per polygon
    std::vector<std::vector<char>> edge;     // per polygon, per edge
    std::vector<std::vector<char>> vertex;   // per polygon, per vertex: an endpoint of a silhouette edge
};

Silhouettes silhouettesFrom(const Scene& scene, const std::vector<Vec3>& normals,
                            const std::vector<std::vector<std::vector<int>>>& neighbours, const Vec3& eye,
                            double tolerance) {
    Silhouettes s;
    const std::size_t count = scene.polygons.size();
    s.facing.resize(count);
    for (std::size_t p = 0; p < count; ++p) {
        const double h = glm::dot(normals[p], eye - scene.polygons[p].vertices[0]);
        s.facing[p] = h > tolerance ? 1 : h < -tolerance ? -1 : 0;
    }
    s.edge.resize(count);
    s.vertex.resize(count);
    for (std::size_t p = 0; p < count; ++p) {
        const std::size_t n = scene.polygons[p].vertices.size();
        s.edge[p].assign(n, 0);
        s.vertex[p].assign(n, 0);
        if (s.facing[p] == 0) continue;  // seen edge-on: casts no shadow from here
        for (std::size_t k = 0; k < n; ++k) {
            // A silhouette edge: no polygon across it, or one that faces the eye the other way.
            bool silhouette = neighbours[p][k].empty();
            for (int q : neighbours[p][k]) silhouette |= s.facing[std::size_t(q)] != s.facing[p];
            if (!silhouette) continue;
            s.edge[p][k] = 1;
            s.vertex[p][k] = s.vertex[p][(k + 1) % n] = 1;
        }
    }
    return s;
}

// The receiver: its polygon, unit normal and the inward unit normals of its edges.
struct Receiver {
    const std::vector<Vec3>& polygon;
    Vec3 normal;
    std::vector<Vec3> inward;
    double height(const Vec3& x) const { return glm::dot(normal, x - polygon[0]); }
};

// Central projection from centre c of the segment x0 x1 onto the receiver's plane,
//     P(x) = c + h_c / (h_c - h(x)) (x - c)          (similar triangles; h: height above the plane)
// clipped to the receiver polygon and to the front of the emitter plane (emitter_normal,
// emitter_point). EV (c an emitter vertex): x on the occluder edge with 0 <= h(x) < h_c. VE (c an
// occluder vertex): x on the emitter edge with h(x) > h_c, projected through c. Every clipping
// constraint is affine in x once multiplied by D = h_c - h(x) (constant sign on the clipped part),
// so the clip is exact in the segment's parameter s and no far-away point is ever formed.
std::optional<std::array<Vec3, 2>> projectAndClip(const Receiver& r, const Vec3& c, const Vec3& x0, const Vec3& x1,
                                                  bool through_centre, const Vec3& emitter_normal,
                                                  const Vec3& emitter_point, double tolerance) {
    const double hc = r.height(c), h0 = r.height(x0), h1 = r.height(x1);
    double s0 = 0.0, s1 = 1.0;
    const double near = 1e-12 * hc;  // keeps D away from 0
    if (!through_centre) {
        if (!keep(h0, h1, s0, s1)) return std::nullopt;                                  // h(x) >= 0
        if (!keep(hc - near - h0, hc - near - h1, s0, s1)) return std::nullopt;          // h(x) < h_c
    } else if (!keep(h0 - hc - near, h1 - hc - near, s0, s1)) {                          // h(x) > h_c
        return std::nullopt;
    }
    const double sign = through_centre ? -1.0 : 1.0;  // the sign of D
    // dot(m, P - q) + t >= 0  <=>  sign * [(dot(m, c - q) + t) D + h_c dot(m, x - c)] >= 0
    auto constraint = [&](const Vec3& m, const Vec3& q, double t) {
        auto g = [&](const Vec3& x, double h) { return sign * ((glm::dot(m, c - q) + t) * (hc - h) + hc * glm::dot(m, x - c)); };
        return keep(g(x0, h0), g(x1, h1), s0, s1);
    };
    for (std::size_t k = 0; k < r.polygon.size(); ++k)
        if (!constraint(r.inward[k], r.polygon[k], tolerance)) return std::nullopt;
    if (!constraint(emitter_normal, emitter_point, 0.0)) return std::nullopt;  // lit side of the emitter
    auto project = [&](double s) {
        const Vec3 x = x0 + s * (x1 - x0);
        return c + (hc / (hc - r.height(x))) * (x - c);
    };
    const std::array<Vec3, 2> out{project(s0), project(s1)};
    if (glm::length(out[1] - out[0]) <= tolerance) return std::nullopt;
    return out;
}

}  // namespace

double boundaryTolerance(const Scene& scene, const ShadowBoundaryOptions& options) {
    return options.tolerance > 0.0 ? options.tolerance : 1e-9 * sceneDiameter(scene);
}

std::vector<std::vector<std::vector<int>>> edgeNeighbours(const Scene& scene, double weld) {
    using Key = std::array<long long, 3>;
    auto quantise = [&](const Vec3& v) {
        return Key{std::llround(v.x / weld), std::llround(v.y / weld), std::llround(v.z / weld)};
    };
    std::map<std::pair<Key, Key>, std::vector<int>> edges;  // undirected edge -> polygons holding it
    for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
        const auto& v = scene.polygons[p].vertices;
        for (std::size_t k = 0; k < v.size(); ++k) {
            Key a = quantise(v[k]), b = quantise(v[(k + 1) % v.size()]);
            if (b < a) std::swap(a, b);
            edges[{a, b}].push_back(int(p));
        }
    }
    std::vector<std::vector<std::vector<int>>> out(scene.polygons.size());
    for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
        const auto& v = scene.polygons[p].vertices;
        out[p].resize(v.size());
        for (std::size_t k = 0; k < v.size(); ++k) {
            Key a = quantise(v[k]), b = quantise(v[(k + 1) % v.size()]);
            if (b < a) std::swap(a, b);
            for (int q : edges[{a, b}])
                if (q != int(p)) out[p][k].push_back(q);
        }
    }
    return out;
}

std::vector<std::vector<BoundarySegment>> shadowBoundaries(const Scene& scene, const ShadowBoundaryOptions& options,
                                                           const RunContext& context) {
    const std::size_t count = scene.polygons.size();
    const double tolerance = boundaryTolerance(scene, options);
    const double diameter = sceneDiameter(scene);
    const double in_plane = 1e-6 * diameter;  // an edge this close to a plane lies in it (D0)
    std::vector<Vec3> normals(count);
    for (std::size_t p = 0; p < count; ++p) normals[p] = polygonUnitNormal(scene.polygons[p].vertices);
    const auto neighbours = edgeNeighbours(scene, 1e-9 * diameter);

    // The emitters, and what each of their vertices sees (independent of the receiver).
    std::vector<int> emitters;
    std::vector<std::vector<Silhouettes>> seen;  // per emitter, per vertex
    for (std::size_t p = 0; p < count; ++p) {
        if (!emits(scene, scene.polygons[p]) || glm::length(normals[p]) == 0.0) continue;
        emitters.push_back(int(p));
        seen.emplace_back();
        if (options.vertex_edge || options.edge_vertex)
            for (const Vec3& v : scene.polygons[p].vertices)
                seen.back().push_back(silhouettesFrom(scene, normals, neighbours, v, tolerance));
    }

    std::vector<std::vector<BoundarySegment>> out(count);
    for (std::size_t r = 0; r < count; ++r) {
        context.throwIfCancelled();
        context.report("mesh", 0.5 * double(r) / double(std::max<std::size_t>(count, 1)));
        const InputPolygon& receiver_polygon = scene.polygons[r];
        if (glm::length(normals[r]) == 0.0) continue;
        Receiver receiver{receiver_polygon.vertices, normals[r], {}};
        for (std::size_t k = 0; k < receiver.polygon.size(); ++k) {
            const Vec3 inward = glm::cross(receiver.normal, receiver.polygon[(k + 1) % receiver.polygon.size()] - receiver.polygon[k]);
            receiver.inward.push_back(glm::length(inward) > 0.0 ? glm::normalize(inward) : Vec3(0.0));
        }
        // Occluders wholly on or behind the receiver's plane cast nothing on it (EV, VE).
        std::vector<char> above(count, 0);
        for (std::size_t o = 0; o < count; ++o)
            for (const Vec3& x : scene.polygons[o].vertices) above[o] |= receiver.height(x) > tolerance;
        auto& segments = out[r];
        auto add = [&](const std::array<Vec3, 2>& s, BoundaryKind kind, int occluder, int emitter) {
            if (!segmentCrossesInterior(receiver.polygon, receiver.normal, s[0], s[1], tolerance)) return;
            for (const BoundarySegment& o : segments) {  // the same segment from another polygon or event
                const double same = 10.0 * tolerance;
                if ((glm::length(o.a - s[0]) <= same && glm::length(o.b - s[1]) <= same) ||
                    (glm::length(o.a - s[1]) <= same && glm::length(o.b - s[0]) <= same))
                    return;
            }
            segments.push_back({s[0], s[1], kind, occluder, emitter});
        };

        // D0: edges of other polygons lying in the receiver's plane.
        if (options.contact)
            for (std::size_t o = 0; o < count; ++o) {
                if (o == r || glm::length(glm::cross(normals[o], receiver.normal)) < 1e-9) continue;  // coplanar (or parallel): no contact edge
                const auto& v = scene.polygons[o].vertices;
                for (std::size_t k = 0; k < v.size(); ++k) {
                    const Vec3 &a = v[k], &b = v[(k + 1) % v.size()];
                    const double ha = receiver.height(a), hb = receiver.height(b);
                    if (std::abs(ha) > in_plane || std::abs(hb) > in_plane) continue;
                    const Vec3 pa = a - ha * receiver.normal, pb = b - hb * receiver.normal;  // onto the plane
                    if (auto s = clipSegmentToConvexPolygon(receiver.polygon, receiver.normal, pa, pb, tolerance))
                        add(*s, BoundaryKind::Contact, int(o), -1);
                }
            }

        for (std::size_t e = 0; e < emitters.size(); ++e) {
            const std::size_t E = std::size_t(emitters[e]);
            if (E == r) continue;
            const auto& ev = scene.polygons[E].vertices;
            const Vec3& en = normals[E];
            // A receiver wholly behind the emitter gets nothing from it.
            bool in_front = false;
            for (const Vec3& x : receiver.polygon) in_front |= glm::dot(en, x - ev[0]) > tolerance;
            if (!in_front) continue;

            // EV: emitter vertex v, silhouette edges of the occluders seen from v.
            if (options.vertex_edge)
                for (std::size_t i = 0; i < ev.size(); ++i) {
                    if (receiver.height(ev[i]) <= tolerance) continue;  // v below the receiver's plane
                    const Silhouettes& s = seen[e][i];
                    for (std::size_t o = 0; o < count; ++o) {
                        if (o == r || o == E || s.facing[o] == 0 || !above[o]) continue;
                        const auto& v = scene.polygons[o].vertices;
                        for (std::size_t k = 0; k < v.size(); ++k) {
                            if (!s.edge[o][k]) continue;
                            if (auto seg = projectAndClip(receiver, ev[i], v[k], v[(k + 1) % v.size()], false, en, ev[0], tolerance))
                                add(*seg, BoundaryKind::VertexEdge, int(o), int(E));
                        }
                    }
                }

            // VE: occluder vertex w (on a silhouette edge seen from either end of the emitter edge),
            // the emitter edge projected through w.
            if (options.edge_vertex)
                for (std::size_t i = 0; i < ev.size(); ++i) {
                    const std::size_t j = (i + 1) % ev.size();
                    const Silhouettes &si = seen[e][i], &sj = seen[e][j];
                    for (std::size_t o = 0; o < count; ++o) {
                        if (o == r || o == E || !above[o]) continue;
                        const auto& v = scene.polygons[o].vertices;
                        for (std::size_t k = 0; k < v.size(); ++k) {
                            if (!si.vertex[o][k] && !sj.vertex[o][k]) continue;
                            const Vec3& w = v[k];
                            if (receiver.height(w) <= tolerance || glm::dot(en, w - ev[0]) <= tolerance) continue;
                            if (auto seg = projectAndClip(receiver, w, ev[i], ev[j], true, en, ev[0], tolerance))
                                add(*seg, BoundaryKind::EdgeVertex, int(o), int(E));
                        }
                    }
                }
        }
    }
    return out;
}

}  // namespace rad
