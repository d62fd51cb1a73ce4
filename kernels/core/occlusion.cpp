#include "core/occlusion.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/context.h"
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

// The exact test of one candidate: can polygon R block some segment from P to Q?
// (box_lo, box_hi) is the open box around P and Q, shrunk by eps.
bool mayBlock(const Patch& P, const Patch& Q, const Patch& R, const Vec3& box_lo, const Vec3& box_hi, double eps,
              double graze) {
    // Cheap rejections first, each implied by the test below: R's box must meet the open
    // box, and some corner of R must reach in front of both shifted planes (the clip keeps
    // nothing otherwise); margins of eps cover the rounding of the clipped corners.
    if (!glm::all(glm::lessThan(R.lo, box_hi + eps)) || !glm::all(glm::greaterThan(R.hi, box_lo - eps))) return false;
    const Vec3 p_plane = P.anchor + P.normal * eps, q_plane = Q.anchor + Q.normal * eps;
    if (!std::any_of(R.points.begin(), R.points.end(), [&](const Vec3& v) { return glm::dot(P.normal, v - p_plane) >= 0.0; }))
        return false;
    if (!std::any_of(R.points.begin(), R.points.end(), [&](const Vec3& v) { return glm::dot(Q.normal, v - q_plane) >= -eps; }))
        return false;
    if (allOnOneSide(P.points, Q.points, R.normal, R.anchor, graze)) return false;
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
    return inside;
}

// A bounding-volume hierarchy over the patches' boxes: median splits along the longest
// axis of the centres, up to kLeaf patches a leaf. It only prunes; every candidate it
// returns still gets the exact test above.
class PatchTree {
public:
    static constexpr std::size_t kLeaf = 4;
    struct Node {
        Vec3 lo{INFINITY}, hi{-INFINITY};
        std::uint32_t first = 0, count = 0;  // a leaf: order_[first, first + count)
        std::uint32_t left = 0, right = 0;   // an inner node (count == 0): its children
    };

    // The patches in the tree's leaf order: neighbours in space are neighbours here.
    const std::vector<std::uint32_t>& order() const { return order_; }

    explicit PatchTree(const std::vector<Patch>& patches) : patches_(patches), order_(patches.size()) {
        std::iota(order_.begin(), order_.end(), 0u);
        if (!patches.empty()) build(0, std::uint32_t(patches.size()));
    }

    // Calls visit(c) for every patch whose box meets the open box (lo, hi) grown by margin
    // and whose box reaches in front of both planes (normal n, through point p) by more than
    // -margin (the margin covers the rounding of clipped corners),
    // until visit returns true; returns whether it did.
    template <class Visit>
    bool any(const Vec3& lo, const Vec3& hi, const Vec3& n1, const Vec3& p1, const Vec3& n2, const Vec3& p2,
             double margin, Visit&& visit) const {
        if (nodes_.empty()) return false;
        std::uint32_t stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& node = nodes_[stack[--top]];
            if (!glm::all(glm::lessThan(node.lo, hi + margin)) || !glm::all(glm::greaterThan(node.hi, lo - margin)))
                continue;
            if (reach(node, n1, p1) < -margin || reach(node, n2, p2) < -margin) continue;
            if (node.count > 0) {
                for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
                    if (visit(order_[k])) return true;
            } else {
                stack[top++] = node.left;
                stack[top++] = node.right;
            }
        }
        return false;
    }

private:
    // The largest signed distance n . (x - p) over the node's box.
    static double reach(const Node& node, const Vec3& n, const Vec3& p) {
        double d = 0.0;
        for (int k = 0; k < 3; ++k) d += n[k] * ((n[k] >= 0.0 ? node.hi[k] : node.lo[k]) - p[k]);
        return d;
    }

    std::uint32_t build(std::uint32_t first, std::uint32_t last) {
        const std::uint32_t index = std::uint32_t(nodes_.size());
        nodes_.emplace_back();
        Vec3 lo(INFINITY), hi(-INFINITY), clo(INFINITY), chi(-INFINITY);
        for (std::uint32_t k = first; k < last; ++k) {
            const Patch& p = patches_[order_[k]];
            lo = glm::min(lo, p.lo);
            hi = glm::max(hi, p.hi);
            clo = glm::min(clo, 0.5 * (p.lo + p.hi));
            chi = glm::max(chi, 0.5 * (p.lo + p.hi));
        }
        nodes_[index].lo = lo;
        nodes_[index].hi = hi;
        if (last - first <= kLeaf) {
            nodes_[index].first = first;
            nodes_[index].count = last - first;
            return index;
        }
        const Vec3 size = chi - clo;
        const int axis = size.x >= size.y && size.x >= size.z ? 0 : (size.y >= size.z ? 1 : 2);
        const std::uint32_t mid = first + (last - first) / 2;
        std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + last,
                         [&](std::uint32_t a, std::uint32_t b) {
                             return patches_[a].lo[axis] + patches_[a].hi[axis] <
                                    patches_[b].lo[axis] + patches_[b].hi[axis];
                         });
        const std::uint32_t left = build(first, mid);
        const std::uint32_t right = build(mid, last);
        nodes_[index].left = left;
        nodes_[index].right = right;
        return index;
    }

    const std::vector<Patch>& patches_;
    std::vector<std::uint32_t> order_;
    std::vector<Node> nodes_;
};

}  // namespace

OcclusionSummary analyseOcclusion(const Mesh& mesh, const RunContext* context) {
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

    const PatchTree tree(patches);
    OcclusionSummary summary;
    summary.polygon_pair_blocked.assign(mesh.polygons.size(), std::vector<bool>(mesh.polygons.size(), false));
    std::atomic<std::size_t> facing_pairs{0}, possibly_blocked{0}, rows_done{0};
    if (context) context->report("occlusion", 0.0);
    // Row P of the table in parallel: each task writes only its own rows.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, patches.size(), 8), [&](const tbb::blocked_range<std::size_t>& rows) {
        std::size_t facing = 0, blocked = 0;
        for (std::size_t a = rows.begin(); a != rows.end(); ++a) {
            if (context) context->throwIfCancelled();
            const Patch& P = patches[a];
            std::vector<bool>& row = summary.polygon_pair_blocked[std::size_t(P.polygon)];
            // Q in the tree's order, so that the blocker of one pair often blocks the next
            // (it is tried first: any blocker gives the same answer).
            std::size_t last_blocker = patches.size();
            for (const std::uint32_t q : tree.order()) {
                const std::size_t b = q;
                if (a == b) continue;
                const Patch& Q = patches[b];
                // Do their front sides face each other at all?
                if (!someInFront(Q.points, P.normal, P.anchor, eps) || !someInFront(P.points, Q.normal, Q.anchor, eps))
                    continue;
                const std::size_t pairs = P.elements * Q.elements;
                facing += pairs;
                const Vec3 box_lo = glm::min(P.lo, Q.lo) + eps, box_hi = glm::max(P.hi, Q.hi) - eps;
                if (last_blocker != patches.size() && last_blocker != b &&
                    mayBlock(P, Q, patches[last_blocker], box_lo, box_hi, eps, graze)) {
                    blocked += pairs;
                    row[std::size_t(Q.polygon)] = true;
                    continue;
                }
                // Only polygons whose boxes meet the pair's box, in front of both planes, can block.
                const bool hit = tree.any(box_lo, box_hi, P.normal, P.anchor + P.normal * eps, Q.normal,
                                          Q.anchor + Q.normal * eps, eps, [&](std::uint32_t c) {
                                              if (c == a || c == b ||
                                                  !mayBlock(P, Q, patches[c], box_lo, box_hi, eps, graze))
                                                  return false;
                                              last_blocker = c;
                                              return true;
                                          });
                if (hit) {
                    blocked += pairs;
                    row[std::size_t(Q.polygon)] = true;
                }
            }
        }
        facing_pairs += facing;
        possibly_blocked += blocked;
        const std::size_t done = rows_done += rows.size();
        if (context) context->report("occlusion", double(done) / double(patches.size()));
    });
    summary.facing_pairs = facing_pairs;
    summary.possibly_blocked = possibly_blocked;
    if (context) context->report("occlusion", 1.0);
    return summary;
}

}  // namespace rad
