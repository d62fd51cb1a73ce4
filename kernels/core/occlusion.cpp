#include "core/occlusion.h"

#include <algorithm>
#include <cmath>

#include "core/geometry.h"

namespace rad {
namespace {

struct Patch {  // the elements cut from one input polygon, as one convex outline
    int polygon = 0;
    std::vector<Vec3> points;
    Vec3 normal{0.0}, anchor{0.0}, lo{INFINITY}, hi{-INFINITY};
    std::size_t elements = 0;
};

// Signed distances of points to a plane: are they all on one closed side?
bool allOnOneSide(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const Vec3& n, const Vec3& p,
                  double eps) {
    bool front = false, back = false;
    for (const auto* set : {&a, &b})
        for (const Vec3& v : *set) {
            const double d = glm::dot(n, v - p);
            front |= d > eps;
            back |= d < -eps;
        }
    return !(front && back);
}

bool someInFront(const std::vector<Vec3>& points, const Vec3& n, const Vec3& p, double eps) {
    return std::any_of(points.begin(), points.end(), [&](const Vec3& v) { return glm::dot(n, v - p) > eps; });
}

}  // namespace

OcclusionSummary analyseOcclusion(const Mesh& mesh) {
    // One patch per input polygon that kept at least one element.
    std::vector<Patch> patches(mesh.polygons.size());
    for (const Element& e : mesh.elements) ++patches[std::size_t(e.polygon)].elements;
    for (std::size_t p = 0; p < patches.size(); ++p) {
        Patch& patch = patches[p];
        patch.polygon = int(p);
        patch.points = mesh.polygons[p].vertices;
        for (const Vec3& x : patch.points) { patch.lo = glm::min(patch.lo, x); patch.hi = glm::max(patch.hi, x); }
        patch.normal = polygonUnitNormal(patch.points);
        patch.anchor = patch.points.front();
    }
    patches.erase(std::remove_if(patches.begin(), patches.end(), [](const Patch& p) { return p.elements == 0; }),
                  patches.end());

    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const Patch& p : patches) { lo = glm::min(lo, p.lo); hi = glm::max(hi, p.hi); }
    const double extent = std::max(glm::length(hi - lo), 1e-300);
    const double eps = 1e-9 * extent;
    // A surface that reaches less than this across another's plane (the measured Cornell
    // box's red wall is 3.2 mm out of plane, split in two) only grazes: not a blocker.
    const double graze = 5e-3 * extent;

    OcclusionSummary summary;
    summary.polygon_pair_blocked.assign(mesh.polygons.size(), std::vector<bool>(mesh.polygons.size(), false));
    for (std::size_t a = 0; a < patches.size(); ++a) {
        for (std::size_t b = 0; b < patches.size(); ++b) {
            if (a == b) continue;
            const Patch &P = patches[a], &Q = patches[b];
            // Do their front sides face each other at all?
            if (!someInFront(Q.points, P.normal, P.anchor, eps) || !someInFront(P.points, Q.normal, Q.anchor, eps))
                continue;
            const std::size_t pairs = P.elements * Q.elements;
            summary.facing_pairs += pairs;
            const Vec3 box_lo = glm::min(P.lo, Q.lo) + eps, box_hi = glm::max(P.hi, Q.hi) - eps;
            for (std::size_t c = 0; c < patches.size(); ++c) {
                if (c == a || c == b) continue;
                const Patch& R = patches[c];
                if (allOnOneSide(P.points, Q.points, R.normal, R.anchor, graze)) continue;
                // The part of R strictly in front of both planes, inside the box.
                std::vector<Vec3> hull = clipToHalfSpace(R.points, P.anchor + P.normal * eps, P.normal);
                hull = clipToHalfSpace(hull, Q.anchor + Q.normal * eps, Q.normal);
                bool inside = false;
                for (const Vec3& v : hull)
                    inside |= glm::all(glm::greaterThan(v, box_lo)) && glm::all(glm::lessThan(v, box_hi));
                // R may also cross the box with all its corners outside; compare boxes too.
                if (!inside && !hull.empty()) {
                    Vec3 rlo(INFINITY), rhi(-INFINITY);
                    for (const Vec3& v : hull) { rlo = glm::min(rlo, v); rhi = glm::max(rhi, v); }
                    inside = glm::all(glm::lessThan(rlo, box_hi)) && glm::all(glm::greaterThan(rhi, box_lo));
                }
                if (inside) {
                    summary.possibly_blocked += pairs;
                    summary.polygon_pair_blocked[std::size_t(P.polygon)][std::size_t(Q.polygon)] = true;
                    break;
                }
            }
        }
    }
    return summary;
}

}  // namespace rad
