#include "meshers/polygon_split.h"

#include <algorithm>
#include <cmath>

namespace rad {

PolygonSplit splitConvexPolygon(const std::vector<Vec3>& polygon, const Vec3& normal, const Vec3& a,
                                const Vec3& b, double tolerance) {
    PolygonSplit out;
    const Vec3 across = glm::cross(normal, b - a);
    const double length = glm::length(across);
    if (length <= 0.0 || polygon.size() < 3) return out;
    const Vec3 m = across / length;  // unit normal of the cutting line, in the polygon's plane
    std::vector<double> d(polygon.size());
    bool any_left = false, any_right = false;
    for (std::size_t i = 0; i < polygon.size(); ++i) {
        d[i] = glm::dot(m, polygon[i] - a);  // signed distance from the line
        any_left |= d[i] > tolerance;
        any_right |= d[i] < -tolerance;
    }
    if (!any_left || !any_right) return out;
    out.split = true;
    // Sutherland-Hodgman against both half-planes at once; a vertex within the tolerance of the
    // line belongs to both pieces, a crossing point is made only where an edge goes from beyond
    // the tolerance on one side to beyond it on the other.
    for (std::size_t i = 0; i < polygon.size(); ++i) {
        const std::size_t j = (i + 1) % polygon.size();
        if (d[i] >= -tolerance) out.left.push_back(polygon[i]);
        if (d[i] <= tolerance) out.right.push_back(polygon[i]);
        if ((d[i] > tolerance && d[j] < -tolerance) || (d[i] < -tolerance && d[j] > tolerance)) {
            const double t = d[i] / (d[i] - d[j]);  // where the edge meets the line
            const Vec3 x = polygon[i] + t * (polygon[j] - polygon[i]);
            out.left.push_back(x);
            out.right.push_back(x);
        }
    }
    return out;
}

std::optional<std::array<Vec3, 2>> clipSegmentToConvexPolygon(const std::vector<Vec3>& polygon, const Vec3& normal,
                                                              const Vec3& a, const Vec3& b, double tolerance) {
    // Cyrus-Beck: p(s) = a + s (b - a) stays inside each edge's inward half-plane,
    // dot(w_k, p(s) - v_k) >= -tolerance with w_k = normal x (v_k+1 - v_k) / |...|.
    double s0 = 0.0, s1 = 1.0;
    for (std::size_t k = 0; k < polygon.size(); ++k) {
        const Vec3 edge = polygon[(k + 1) % polygon.size()] - polygon[k];
        const Vec3 inward = glm::cross(normal, edge);
        const double length = glm::length(inward);
        if (length <= 0.0) continue;
        const Vec3 w = inward / length;
        const double f0 = glm::dot(w, a - polygon[k]) + tolerance;
        const double f1 = glm::dot(w, b - polygon[k]) + tolerance;
        if (f0 < 0.0 && f1 < 0.0) return std::nullopt;
        if (f0 < 0.0) s0 = std::max(s0, f0 / (f0 - f1));       // enters here
        else if (f1 < 0.0) s1 = std::min(s1, f0 / (f0 - f1));  // leaves here
        if (s0 >= s1) return std::nullopt;
    }
    const std::array<Vec3, 2> clipped{a + s0 * (b - a), a + s1 * (b - a)};
    if (glm::length(clipped[1] - clipped[0]) <= tolerance) return std::nullopt;
    return clipped;
}

bool segmentCrossesInterior(const std::vector<Vec3>& polygon, const Vec3& normal, const Vec3& a, const Vec3& b,
                            double tolerance) {
    if (!clipSegmentToConvexPolygon(polygon, normal, a, b, tolerance)) return false;
    const Vec3 across = glm::cross(normal, b - a);
    const double length = glm::length(across);
    if (length <= 0.0) return false;
    bool left = false, right = false;
    for (const Vec3& v : polygon) {
        const double d = glm::dot(across, v - a) / length;
        left |= d > tolerance;
        right |= d < -tolerance;
    }
    return left && right;
}

std::vector<Vec3> removeCollinearVertices(const std::vector<Vec3>& polygon, double tolerance) {
    std::vector<Vec3> p = polygon;
    bool changed = true;
    while (changed && p.size() >= 3) {
        changed = false;
        for (std::size_t i = 0; i < p.size() && p.size() >= 3; ++i) {
            const Vec3& prev = p[(i + p.size() - 1) % p.size()];
            const Vec3& next = p[(i + 1) % p.size()];
            const Vec3 chord = next - prev;
            const double chord_length = glm::length(chord);
            // distance of p[i] from its neighbours' line (or from prev when they coincide)
            const double off = chord_length > 0.0 ? glm::length(glm::cross(chord, p[i] - prev)) / chord_length
                                                  : glm::length(p[i] - prev);
            if (glm::length(p[i] - prev) <= tolerance || off <= tolerance) {
                p.erase(p.begin() + long(i));
                changed = true;
                break;
            }
        }
    }
    if (p.size() < 3) p.clear();
    return p;
}

std::vector<std::vector<Vec3>> splitAlongSegments(const std::vector<Vec3>& polygon, const Vec3& normal,
                                                  const std::vector<std::array<Vec3, 2>>& segments, double tolerance) {
    std::vector<std::vector<Vec3>> pieces{polygon};
    // Collinear vertices are dropped far below the cutting tolerance, so that the area moves
    // by less than tolerance^2-ish amounts while element corners stay strictly convex.
    const double clean = tolerance * 1e-2;
    for (const auto& [a, b] : segments) {
        std::vector<std::vector<Vec3>> next;
        next.reserve(pieces.size() + 1);
        for (auto& piece : pieces) {
            if (!segmentCrossesInterior(piece, normal, a, b, tolerance)) {
                next.push_back(std::move(piece));
                continue;
            }
            PolygonSplit cut = splitConvexPolygon(piece, normal, a, b, tolerance);
            if (!cut.split) {
                next.push_back(std::move(piece));
                continue;
            }
            for (auto* side : {&cut.left, &cut.right}) {
                std::vector<Vec3> cleaned = removeCollinearVertices(*side, clean);
                if (!cleaned.empty()) next.push_back(std::move(cleaned));
            }
        }
        pieces = std::move(next);
    }
    return pieces;
}

}  // namespace rad
