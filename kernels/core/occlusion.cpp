#include "core/occlusion.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "core/context.h"
#include "core/geometry.h"

namespace rad {
namespace {

// A polygon's corners, held elsewhere (in one array for all patches, in the tree's order).
struct Corners {
    const Vec3* first = nullptr;
    std::size_t count = 0;
    const Vec3* begin() const { return first; }
    const Vec3* end() const { return first + count; }
    const Vec3* data() const { return first; }
    std::size_t size() const { return count; }
};

struct Patch {  // the elements cut from one input polygon, as one convex outline
    int polygon = 0;
    Corners points;
    Vec3 normal{0.0}, anchor{0.0}, lo{INFINITY}, hi{-INFINITY};
    double diameter = 0.0;  // the largest distance between two corners
    std::size_t elements = 0;
};

// The largest distance between two corners of P and Q together.
double jointDiameter(const Patch& P, const Patch& Q) {
    double d = std::max(P.diameter, Q.diameter);
    for (const Vec3& u : P.points)
        for (const Vec3& v : Q.points) d = std::max(d, glm::length(u - v));
    return d;
}

// Signed distances of points to a plane: are they all on one closed side?
bool allOnOneSide(const Corners& a, const Corners& b, const Vec3& n, const Vec3& p, double eps) {
    bool front = false, back = false;
    for (const auto* set : {&a, &b})
        for (const Vec3& v : *set) {
            const double d = glm::dot(n, v - p);
            front |= d > eps;
            back |= d < -eps;
        }
    return !(front && back);
}

bool someInFront(const Corners& points, const Vec3& n, const Vec3& p, double eps) {
    return std::any_of(points.begin(), points.end(), [&](const Vec3& v) { return glm::dot(n, v - p) > eps; });
}

// Clips a polygon to the half-space n . (x - p) >= 0, as clipToHalfSpace (core/geometry.cpp)
// does, line for line, into `out` (room for twice the corners: each edge gives at most two):
// the same points, without allocating.
std::size_t clipInto(const Vec3* polygon, std::size_t count, const Vec3& plane_point, const Vec3& plane_normal,
                     Vec3* out) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < count; ++i) {
        const Vec3& a = polygon[i];
        const Vec3& b = polygon[(i + 1) % count];
        const double da = glm::dot(plane_normal, a - plane_point);
        const double db = glm::dot(plane_normal, b - plane_point);
        if (da >= 0.0) out[kept++] = a;
        if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) {  // a strict crossing only
            const double t = da / (da - db);  // where the edge crosses the plane
            out[kept++] = a + t * (b - a);
        }
    }
    return kept;
}

// One unordered pair {P, Q} and what the tests of its candidates R share: the open box
// around P and Q (shrunk by eps) and both planes shifted by eps to their fronts.
struct PairTest {
    const Patch& P;
    const Patch& Q;
    Vec3 box_lo, box_hi, p_plane, q_plane;
    double eps, graze;

    PairTest(const Patch& p, const Patch& q, double eps_, double graze_)
        : P(p), Q(q), box_lo(glm::min(p.lo, q.lo) + eps_), box_hi(glm::max(p.hi, q.hi) - eps_),
          p_plane(p.anchor + p.normal * eps_), q_plane(q.anchor + q.normal * eps_), eps(eps_), graze(graze_) {}

    // The cheap rejections of R, the same for both orders and each implied by the exact test
    // below: R's box must meet the box (margins of eps cover the rounding of clipped corners),
    // some corner of R must reach in front of both shifted planes (the clip keeps nothing
    // otherwise), and R's plane must have P and Q on both sides.
    bool mayBlockEitherWay(const Patch& R) const {
        if (!glm::all(glm::lessThan(R.lo, box_hi + eps)) || !glm::all(glm::greaterThan(R.hi, box_lo - eps)))
            return false;
        if (!std::any_of(R.points.begin(), R.points.end(), [&](const Vec3& v) { return glm::dot(P.normal, v - p_plane) >= -eps; }))
            return false;
        if (!std::any_of(R.points.begin(), R.points.end(), [&](const Vec3& v) { return glm::dot(Q.normal, v - q_plane) >= -eps; }))
            return false;
        return !allOnOneSide(P.points, Q.points, R.normal, R.anchor, graze);
    }

    // The exact tests: can R block some segment from P to Q (forward), from Q to P (backward)?
    bool blocksForward(const Patch& R) const { return clipMeetsBox(R, P.normal, p_plane, Q.normal, q_plane); }
    bool blocksBackward(const Patch& R) const { return clipMeetsBox(R, Q.normal, q_plane, P.normal, p_plane); }

private:
    // The part of R strictly in front of the first plane, then of the second (in this order:
    // the other order can round differently), must lie inside the open box.
    bool clipMeetsBox(const Patch& R, const Vec3& n1, const Vec3& p1, const Vec3& n2, const Vec3& p2) const {
        // A corner of R in front of both shifted planes (by the clip's own test, da >= 0) is kept
        // unchanged by both clips: if it is inside the box, so is the clipped polygon (no clip needed).
        for (const Vec3& v : R.points)
            if (glm::dot(n1, v - p1) >= 0.0 && glm::dot(n2, v - p2) >= 0.0 && glm::all(glm::greaterThan(v, box_lo)) &&
                glm::all(glm::lessThan(v, box_hi)))
                return true;
        // Each clip at most doubles the corners (each edge gives at most two).
        constexpr std::size_t kSmall = 32;  // up to octagons: on the stack
        Vec3 small_a[kSmall], small_b[kSmall];
        std::vector<Vec3> large_a, large_b;
        Vec3 *first = small_a, *second = small_b;
        if (4 * R.points.size() > kSmall) {
            large_a.resize(2 * R.points.size());
            large_b.resize(4 * R.points.size());
            first = large_a.data();
            second = large_b.data();
        }
        const std::size_t n_first = clipInto(R.points.data(), R.points.size(), p1, n1, first);
        const std::size_t n_second = n_first == 0 ? 0 : clipInto(first, n_first, p2, n2, second);
        bool inside = false;
        for (std::size_t k = 0; k < n_second; ++k)
            inside |= glm::all(glm::greaterThan(second[k], box_lo)) && glm::all(glm::lessThan(second[k], box_hi));
        // R may also cross the box with all its corners outside; compare boxes too.
        if (!inside && n_second > 0) {
            Vec3 rlo(INFINITY), rhi(-INFINITY);
            for (std::size_t k = 0; k < n_second; ++k) { rlo = glm::min(rlo, second[k]); rhi = glm::max(rhi, second[k]); }
            inside = glm::all(glm::lessThan(rlo, box_hi)) && glm::all(glm::greaterThan(rhi, box_lo));
        }
        return inside;
    }
};

// The blockers found last, most recent first: a blocker of one pair often blocks the next.
class RecentBlockers {
public:
    static constexpr int kSize = 4;
    // Calls found(c) for each in order until done(); each for which it returns true moves to the front.
    template <class Found, class Done>
    void tryEach(Found&& found, Done&& done) {
        for (int k = 0; k < count_ && !done(); ++k)
            if (found(at_[k])) std::rotate(at_, at_ + k, at_ + k + 1);
    }
    void add(std::size_t c) {
        if (count_ < kSize) ++count_;
        std::copy_backward(at_, at_ + count_ - 1, at_ + count_);
        at_[0] = c;
    }

private:
    std::size_t at_[kSize] = {};
    int count_ = 0;
};

// A square matrix of bits, 64 to a word, rows padded to whole 64 x 64 tiles; rows written by
// different threads do not share words.
class BitMatrix {
public:
    explicit BitMatrix(std::size_t n) : words_((n + 63) / 64), bits_(64 * words_ * words_, 0) {}
    void set(std::size_t row, std::size_t column) { bits_[row * words_ + column / 64] |= std::uint64_t(1) << (column % 64); }
    // Calls visit(column) for the set bits of a row, ascending.
    template <class Visit>
    void forEachInRow(std::size_t row, Visit&& visit) const {
        for (std::size_t w = 0; w < words_; ++w)
            for (std::uint64_t bits = bits_[row * words_ + w]; bits != 0; bits &= bits - 1)
                visit(64 * w + std::size_t(__builtin_ctzll(bits)));
    }
    // In place, tile by tile (each pair of tiles swapped by one task).
    void transpose() {
        tbb::parallel_for(std::size_t(0), words_, [&](std::size_t i) {
            std::uint64_t a[64], b[64];
            for (std::size_t j = i; j < words_; ++j) {
                for (std::size_t r = 0; r < 64; ++r) a[r] = word(64 * i + r, j), b[r] = word(64 * j + r, i);
                transposeTile(a);
                transposeTile(b);
                for (std::size_t r = 0; r < 64; ++r) word(64 * i + r, j) = b[r], word(64 * j + r, i) = a[r];
            }
        });
    }

private:
    std::uint64_t& word(std::size_t row, std::size_t w) { return bits_[row * words_ + w]; }
    // Bit c of t[r] to bit r of t[c]: the halves off the diagonal swapped, then the quarters
    // within each half, and so on down to single bits.
    static void transposeTile(std::uint64_t t[64]) {
        std::uint64_t mask = 0x00000000FFFFFFFFull;  // the low half of each block of 2 j columns
        for (std::size_t j = 32; j != 0; j >>= 1, mask ^= mask << j)
            for (std::size_t k = 0; k < 64; k = ((k | j) + 1) & ~j) {  // the rows with bit j clear
                const std::uint64_t swap = ((t[k] >> j) ^ t[k | j]) & mask;
                t[k | j] ^= swap;
                t[k] ^= swap << j;
            }
    }

    std::size_t words_;
    std::vector<std::uint64_t> bits_;
};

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
        std::uint32_t end = 0;               // any node: it holds order_[.., end), from its first leaf's first
    };

    // Calls visit(k) for the positions k > after in order(), ascending, of every patch that
    // may reach in front of the plane (normal n, through p) by more than `threshold`: the
    // subtrees whose boxes reach less are skipped whole.
    template <class Visit>
    void forEachAfter(std::size_t after, const Vec3& n, const Vec3& p, double threshold, Visit&& visit) const {
        if (nodes_.empty()) return;
        std::uint32_t stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& node = nodes_[stack[--top]];
            if (node.end <= after + 1 || reach(node, n, p) < threshold) continue;
            if (node.count > 0) {
                for (std::size_t k = std::max<std::size_t>(node.first, after + 1); k < node.end; ++k) visit(k);
            } else {
                stack[top++] = node.right;  // the left child (lower positions) first
                stack[top++] = node.left;
            }
        }
    }

    // The patches in the tree's leaf order: neighbours in space are neighbours here.
    const std::vector<std::uint32_t>& order() const { return order_; }
    // After the patches have been put in that order: patch k is at position k.
    void renumber() { std::iota(order_.begin(), order_.end(), 0u); }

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
        nodes_[index].end = last;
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
        const std::vector<Vec3>& vertices = mesh.polygons[p].vertices;
        patch.polygon = int(p);
        patch.points = {vertices.data(), vertices.size()};
        for (const Vec3& x : vertices) { patch.lo = glm::min(patch.lo, x); patch.hi = glm::max(patch.hi, x); }
        patch.normal = polygonUnitNormal(vertices);
        patch.anchor = vertices.front();
        for (const Vec3& u : vertices)
            for (const Vec3& v : vertices) patch.diameter = std::max(patch.diameter, glm::length(u - v));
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
    // Two polygons within this distance of each other (corner to corner) have no plane with
    // them on both sides by more than graze (the distances differ by at most the diameter),
    // so no third polygon can block them; the margin is far above the rounding of those distances.
    const double no_blocker_diameter = 2.0 * graze * (1.0 - 1e-6);

    PatchTree tree(patches);
    // The patches, and their corners in one array, in the tree's order: the rows below walk
    // them in that order (memory in the order it is read).
    {
        std::vector<Patch> sorted;
        sorted.reserve(patches.size());
        for (const std::uint32_t k : tree.order()) sorted.push_back(patches[k]);
        patches = std::move(sorted);
        tree.renumber();
    }
    std::size_t corner_count = 0;
    for (const Patch& p : patches) corner_count += p.points.size();
    std::vector<Vec3> corners;
    corners.reserve(corner_count);
    for (Patch& p : patches) {
        const Vec3* first = corners.data() + corners.size();
        corners.insert(corners.end(), p.points.begin(), p.points.end());
        p.points = {first, p.points.size()};
    }
    const std::vector<std::uint32_t>& order = tree.order();
    const std::size_t count = patches.size();
    OcclusionSummary summary;
    summary.polygon_pair_blocked.assign(mesh.polygons.size(), std::vector<bool>(mesh.polygons.size(), false));
    // Each unordered pair {P, Q} is looked at once, by the row of whichever comes first in the
    // tree's order; the answer for (Q, P) is kept in P's row of `behind` (by position in that
    // order) and moved to Q's row at the end, so that each task writes only its own rows.
    BitMatrix behind(count);
    std::atomic<std::size_t> facing_pairs{0}, possibly_blocked{0}, rows_done{0};
    if (context) context->report("occlusion", 0.0);
    // Per thread, the blocker last found by a search for each Q: the rows a thread takes come
    // in runs of neighbours, and what blocked (P', Q) often blocks (P, Q).
    constexpr std::uint32_t kNone = ~std::uint32_t(0);
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> searched_blockers(
        [&] { return std::vector<std::uint32_t>(count, kNone); });
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 8), [&](const tbb::blocked_range<std::size_t>& rows) {
        std::vector<std::uint32_t>& last_blocker = searched_blockers.local();
        std::size_t facing = 0, blocked = 0;
        for (std::size_t r = rows.begin(); r != rows.end(); ++r) {
            if (context) context->throwIfCancelled();
            const std::size_t a = order[r];
            const Patch& P = patches[a];
            std::vector<bool>& row = summary.polygon_pair_blocked[std::size_t(P.polygon)];
            // The blockers of the last pairs, tried first: neighbours in the tree's order are
            // neighbours in space, and any blocker gives the same answer.
            RecentBlockers recent;
            // The patches after P in the tree's order; subtrees wholly behind P's plane are
            // skipped (their boxes reach less than eps / 2 in front of it, so no corner reaches
            // eps: the margin is far above the rounding of the two sums).
            tree.forEachAfter(r, P.normal, P.anchor, 0.5 * eps, [&](std::size_t s) {
                const std::size_t b = order[s];
                const Patch& Q = patches[b];
                // Do their front sides face each other at all? (The same test both ways.)
                if (!someInFront(Q.points, P.normal, P.anchor, eps) || !someInFront(P.points, Q.normal, Q.anchor, eps))
                    return;
                const std::size_t pairs = P.elements * Q.elements;
                facing += 2 * pairs;
                if (glm::distance(glm::min(P.lo, Q.lo), glm::max(P.hi, Q.hi)) <= std::sqrt(3.0) * no_blocker_diameter &&
                    jointDiameter(P, Q) <= no_blocker_diameter)
                    return;  // (a box's diagonal is at most sqrt(3) times the diameter of what it bounds)
                const PairTest pair(P, Q, eps, graze);
                // forward: R blocks some segment P -> Q; backward: Q -> P. Candidates that pass the
                // cheap rejections get the exact test in each direction still open; `found`
                // says whether R answered one.
                bool forward = false, back = false;
                auto found = [&](std::size_t c) {
                    if (c == a || c == b || !pair.mayBlockEitherWay(patches[c])) return false;
                    const bool now_forward = !forward && pair.blocksForward(patches[c]);
                    const bool now_back = !back && pair.blocksBackward(patches[c]);
                    forward |= now_forward;
                    back |= now_back;
                    return now_forward || now_back;
                };
                recent.tryEach(found, [&] { return forward && back; });
                if ((!forward || !back) && last_blocker[b] != kNone && found(last_blocker[b])) recent.add(last_blocker[b]);
                // Only polygons whose boxes meet the pair's box, in front of both planes, can block.
                if (!forward || !back)
                    tree.any(pair.box_lo, pair.box_hi, P.normal, pair.p_plane, Q.normal, pair.q_plane, eps,
                             [&](std::uint32_t c) {
                                 if (found(c)) recent.add(c), last_blocker[b] = c;
                                 return forward && back;
                             });
                if (forward) {
                    blocked += pairs;
                    row[std::size_t(Q.polygon)] = true;
                }
                if (back) {
                    blocked += pairs;
                    behind.set(a, b);
                }
            });
        }
        facing_pairs += facing;
        possibly_blocked += blocked;
        const std::size_t done = rows_done += rows.size();
        if (context) context->report("occlusion", 0.95 * double(done) / double(count));
    });
    // The answers for (Q, P) into Q's rows (each task its own rows).
    behind.transpose();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& rows) {
        for (std::size_t b = rows.begin(); b != rows.end(); ++b) {
            std::vector<bool>& row = summary.polygon_pair_blocked[std::size_t(patches[b].polygon)];
            behind.forEachInRow(b, [&](std::size_t a) { row[std::size_t(patches[a].polygon)] = true; });
        }
    });
    summary.facing_pairs = facing_pairs;
    summary.possibly_blocked = possibly_blocked;
    if (context) context->report("occlusion", 1.0);
    return summary;
}

}  // namespace rad
