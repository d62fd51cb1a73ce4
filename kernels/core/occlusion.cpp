#include "core/occlusion.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <mutex>
#include <cmath>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "core/context.h"
#include "core/geometry.h"
#include "formfactors/embree_scene.h"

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

    // Calls visit(k) for the positions k >= first in order(), ascending, of every patch that
    // may reach in front of the plane (normal n, through p) by more than `threshold`: the
    // subtrees whose boxes reach less are skipped whole. Stops when visit returns true.
    template <class Visit>
    void forEachFrom(std::size_t first, const Vec3& n, const Vec3& p, double threshold, Visit&& visit) const {
        if (nodes_.empty()) return;
        std::uint32_t stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& node = nodes_[stack[--top]];
            if (node.end <= first || reach(node, n, p) < threshold) continue;
            if (node.count > 0) {
                for (std::size_t k = std::max<std::size_t>(node.first, first); k < node.end; ++k)
                    if (visit(k)) return;
            } else {
                stack[top++] = node.right;  // the left child (lower positions) first
                stack[top++] = node.left;
            }
        }
    }
    std::size_t nodeBytes() const { return nodes_.capacity() * sizeof(Node) + order_.capacity() * sizeof(std::uint32_t); }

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

// SplitMix64: the candidate pairs of the ray phase, the same on every run.
std::uint64_t mix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

constexpr std::uint32_t kNone = ~std::uint32_t(0);

}  // namespace

// The patches in the tree's order (position k is patch k) and what every question shares.
struct OcclusionAnalysis::Impl {
    const Mesh& mesh;
    std::vector<Patch> patches;
    std::vector<Vec3> corners;  // every patch's corners, in the patches' order
    std::unique_ptr<PatchTree> tree;
    std::vector<int> position;  // input polygon -> its patch, -1 for a polygon without elements
    double eps = 0.0, graze = 0.0, no_blocker_diameter = 0.0;
    // The rows made on demand (mayBeBlocked), by position, one bit per position.
    std::size_t words = 0;
    std::unique_ptr<std::once_flag[]> row_once;
    std::vector<std::vector<std::uint64_t>> rows;
    std::atomic<std::size_t> rows_made{0};
    std::once_flag scene_once;
    SceneOcclusion scene;  // sceneLevel()'s answer, once made
    // Set once sceneLevel() has looked at every pair and found none possibly blocked: then every
    // entry of the table is 0, and mayBeBlocked() answers without making a row.
    std::atomic<bool> nothing_blocked{false};
    // Per thread, the blocker last found by a search for each Q: the rows a thread takes come
    // in runs of neighbours, and what blocked (P', Q) often blocks (P, Q).
    mutable tbb::enumerable_thread_specific<std::vector<std::uint32_t>> last_blockers;

    enum class Want { Forward, Both, Either };
    struct Answer {
        bool facing = false, forward = false, back = false;
        std::size_t pairs = 0;         // element pairs one direction stands for
        std::uint32_t blocker = kNone;  // the last blocker found
    };

    explicit Impl(const Mesh& m);
    // The pair (a, b) by positions: do they face, and does some third patch block it forward
    // (a segment from a to b), backward, as `want` asks?
    Answer test(std::size_t a, std::size_t b, Want want, RecentBlockers& recent, std::vector<std::uint32_t>& last) const;
    // Does patch c block the pair (a, b) one way or the other, by the test above?
    bool confirms(std::size_t a, std::size_t b, std::size_t c) const;
    const std::vector<std::uint64_t>& row(std::size_t a);
    // sceneLevel(): rays first (when given), then the rows until one pair is blocked.
    SceneOcclusion firstBlocked(const RunContext* context, const EmbreeScene* rays);
    bool facing(const Patch& P, const Patch& Q) const {
        return someInFront(Q.points, P.normal, P.anchor, eps) && someInFront(P.points, Q.normal, Q.anchor, eps);
    }
    // A facing pair whose corners all lie within no_blocker_diameter of each other: no plane has
    // them on both sides by more than graze, so no third polygon can block them.
    bool tooCloseToBlock(const Patch& P, const Patch& Q) const {
        // (a box's diagonal is at most sqrt(3) times the diameter of what it bounds)
        return glm::distance(glm::min(P.lo, Q.lo), glm::max(P.hi, Q.hi)) <= std::sqrt(3.0) * no_blocker_diameter &&
               jointDiameter(P, Q) <= no_blocker_diameter;
    }
    std::vector<std::uint32_t>& lastBlockers() const { return last_blockers.local(); }
};

OcclusionAnalysis::Impl::Impl(const Mesh& m)
    : mesh(m), last_blockers([this] { return std::vector<std::uint32_t>(patches.size(), kNone); }) {
    // One patch per input polygon that kept at least one element.
    patches.resize(mesh.polygons.size());
    for (const Element& e : mesh.elements) ++patches[std::size_t(e.polygon)].elements;
    for (std::size_t p = 0; p < patches.size(); ++p) {
        Patch& patch = patches[p];
        const std::vector<Vec3>& vertices = mesh.polygons[p].vertices;
        patch.polygon = int(p);
        patch.points = {vertices.data(), vertices.size()};
        if (patch.elements == 0) continue;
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
    eps = 1e-9 * extent;
    // A surface that reaches less than this across another's plane (the measured Cornell
    // box's red wall is 3.2 mm out of plane, split in two) only grazes: not a blocker.
    graze = 5e-3 * extent;
    // Two polygons within this distance of each other (corner to corner) have no plane with
    // them on both sides by more than graze (the distances differ by at most the diameter);
    // the margin is far above the rounding of those distances.
    no_blocker_diameter = 2.0 * graze * (1.0 - 1e-6);

    tree = std::make_unique<PatchTree>(patches);
    // The patches, and their corners in one array, in the tree's order: the rows walk them in
    // that order (memory in the order it is read).
    {
        std::vector<Patch> sorted;
        sorted.reserve(patches.size());
        for (const std::uint32_t k : tree->order()) sorted.push_back(patches[k]);
        patches = std::move(sorted);
        tree->renumber();
    }
    std::size_t corner_count = 0;
    for (const Patch& p : patches) corner_count += p.points.size();
    corners.reserve(corner_count);
    for (Patch& p : patches) {
        const Vec3* first = corners.data() + corners.size();
        corners.insert(corners.end(), p.points.begin(), p.points.end());
        p.points = {first, p.points.size()};
    }
    position.assign(mesh.polygons.size(), -1);
    for (std::size_t k = 0; k < patches.size(); ++k) position[std::size_t(patches[k].polygon)] = int(k);
    words = (patches.size() + 63) / 64;
    row_once = std::make_unique<std::once_flag[]>(patches.size());
    rows.resize(patches.size());
}

OcclusionAnalysis::Impl::Answer OcclusionAnalysis::Impl::test(std::size_t a, std::size_t b, Want want,
                                                              RecentBlockers& recent,
                                                              std::vector<std::uint32_t>& last) const {
    const Patch& P = patches[a];
    const Patch& Q = patches[b];
    Answer out;
    if (!facing(P, Q)) return out;
    out.facing = true;
    out.pairs = P.elements * Q.elements;
    if (tooCloseToBlock(P, Q)) return out;
    const PairTest pair(P, Q, eps, graze);
    // forward: R blocks some segment P -> Q; backward: Q -> P. Candidates that pass the cheap
    // rejections get the exact test in each direction still open (and wanted); `found` says
    // whether R answered one.
    bool forward = false, back = false;
    const bool want_back = want != Want::Forward;
    auto done = [&] {
        if (want == Want::Forward) return forward;
        if (want == Want::Either) return forward || back;
        return forward && back;
    };
    auto found = [&](std::size_t c) {
        if (c == a || c == b || !pair.mayBlockEitherWay(patches[c])) return false;
        const bool now_forward = !forward && pair.blocksForward(patches[c]);
        const bool now_back = want_back && !back && !(want == Want::Either && now_forward) && pair.blocksBackward(patches[c]);
        forward |= now_forward;
        back |= now_back;
        if (now_forward || now_back) out.blocker = std::uint32_t(c);
        return now_forward || now_back;
    };
    // The blockers of the last pairs, tried first: neighbours in the tree's order are
    // neighbours in space, and any blocker gives the same answer.
    recent.tryEach(found, done);
    if (!done() && last[b] != kNone && found(last[b])) recent.add(last[b]);
    // Only polygons whose boxes meet the pair's box, in front of both planes, can block.
    if (!done())
        tree->any(pair.box_lo, pair.box_hi, P.normal, pair.p_plane, Q.normal, pair.q_plane, eps, [&](std::uint32_t c) {
            if (found(c)) recent.add(c), last[b] = c;
            return done();
        });
    out.forward = forward;
    out.back = back;
    return out;
}

bool OcclusionAnalysis::Impl::confirms(std::size_t a, std::size_t b, std::size_t c) const {
    if (a == b || c == a || c == b) return false;
    const Patch& P = patches[a];
    const Patch& Q = patches[b];
    if (!facing(P, Q) || tooCloseToBlock(P, Q)) return false;
    const PairTest pair(P, Q, eps, graze);
    const Patch& R = patches[c];
    return pair.mayBlockEitherWay(R) && (pair.blocksForward(R) || pair.blocksBackward(R));
}

const std::vector<std::uint64_t>& OcclusionAnalysis::Impl::row(std::size_t a) {
    std::call_once(row_once[a], [&] {
        std::vector<std::uint64_t> bits(words, 0);
        std::vector<std::uint32_t>& last = lastBlockers();
        RecentBlockers recent;
        const Patch& P = patches[a];
        // Every other patch, but those wholly behind P's plane (their boxes reach less than
        // eps / 2 in front of it, so no corner reaches eps: the margin is far above the
        // rounding of the two sums); the forward test alone, P -> Q, is this row's entry.
        tree->forEachFrom(0, P.normal, P.anchor, 0.5 * eps, [&](std::size_t b) {
            if (b != a && test(a, b, Want::Forward, recent, last).forward) bits[b / 64] |= std::uint64_t(1) << (b % 64);
            return false;
        });
        rows[a] = std::move(bits);
        rows_made.fetch_add(1, std::memory_order_relaxed);
    });
    return rows[a];
}

OcclusionAnalysis::OcclusionAnalysis(const Mesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}
OcclusionAnalysis::~OcclusionAnalysis() = default;

bool OcclusionAnalysis::mayBeBlocked(int polygon_a, int polygon_b) const {
    const int a = impl_->position[std::size_t(polygon_a)], b = impl_->position[std::size_t(polygon_b)];
    if (a < 0 || b < 0 || a == b || impl_->nothing_blocked.load(std::memory_order_acquire)) return false;
    return (impl_->row(std::size_t(a))[std::size_t(b) / 64] >> (std::size_t(b) % 64)) & 1u;
}

bool OcclusionAnalysis::anyBlockedFrom(int polygon_a) const {
    const int a = impl_->position[std::size_t(polygon_a)];
    if (a < 0 || impl_->nothing_blocked.load(std::memory_order_acquire)) return false;
    const std::vector<std::uint64_t>& bits = impl_->row(std::size_t(a));
    return std::any_of(bits.begin(), bits.end(), [](std::uint64_t w) { return w != 0; });
}

std::size_t OcclusionAnalysis::rowsComputed() const { return impl_->rows_made.load(); }

double OcclusionAnalysis::bytes() const {
    const Impl& m = *impl_;
    double total = double(sizeof(Impl)) + double(m.patches.capacity() * sizeof(Patch)) +
                   double(m.corners.capacity() * sizeof(Vec3)) + double(m.position.capacity() * sizeof(int)) +
                   double(m.tree->nodeBytes()) + double(m.patches.size() * sizeof(std::once_flag)) +
                   double(m.rows.capacity() * sizeof(std::vector<std::uint64_t>));
    total += double(m.rows_made.load()) * double(m.words * sizeof(std::uint64_t));
    for (const auto& last : m.last_blockers) total += double(last.capacity() * sizeof(std::uint32_t));
    return total;
}

const SceneOcclusion& OcclusionAnalysis::sceneLevel(const RunContext* context, const EmbreeScene* rays) const {
    std::call_once(impl_->scene_once, [&] {
        impl_->scene = impl_->firstBlocked(context, rays);
        if (impl_->scene.complete && !impl_->scene.possibly_blocked)
            impl_->nothing_blocked.store(true, std::memory_order_release);
    });
    return impl_->scene;
}

SceneOcclusion OcclusionAnalysis::Impl::firstBlocked(const RunContext* context, const EmbreeScene* rays) {
    Impl& m = *this;
    SceneOcclusion out;
    const std::size_t count = m.patches.size();
    if (context) context->report("occlusion", 0.0);
    std::mutex first_mutex;
    std::atomic<bool> found{false};
    auto record = [&](std::size_t a, std::size_t b, std::size_t c, bool by_ray) {
        std::lock_guard<std::mutex> lock(first_mutex);
        if (found.load()) return;
        out.polygon_a = m.patches[a].polygon;
        out.polygon_b = m.patches[b].polygon;
        out.blocker = m.patches[c].polygon;
        out.found_by_ray = by_ray;
        found = true;
    };

    // 1. Rays between the centroids of facing element pairs, both ends drawn by area (a fixed
    //    sequence: the large surfaces that carry most of the light first): the first polygon hit
    //    between them is a candidate blocker, and the pair's exact test decides. An unconfirmed
    //    hit (a grazing neighbour) proves nothing; neither does a miss.
    const std::size_t n = m.mesh.elements.size();
    if (rays && n > 1 && count > 2) {
        constexpr std::size_t kBatches = 64, kBatch = 256;
        std::vector<double> cumulative(n);  // cumulative[i]: the area of elements 0..i
        double area = 0.0;
        for (std::size_t i = 0; i < n; ++i) cumulative[i] = area += m.mesh.elements[i].area;
        auto byArea = [&](std::uint64_t bits) -> const Element& {
            const double u = double(bits >> 11) * 0x1.0p-53 * area;  // uniform in [0, area)
            const auto at = std::upper_bound(cumulative.begin(), cumulative.end(), u);
            return m.mesh.elements[std::min<std::size_t>(std::size_t(at - cumulative.begin()), n - 1)];
        };
        std::atomic<std::size_t> cast{0};
        tbb::parallel_for(std::size_t(0), kBatches, [&](std::size_t batch) {
            if (found.load(std::memory_order_relaxed)) return;
            if (context) context->throwIfCancelled();
            const FlushDenormalsGuard guard;
            RTCIntersectContext ray_context;
            rtcInitIntersectContext(&ray_context);
            std::size_t here = 0;
            for (std::size_t k = 0; k < kBatch && !found.load(std::memory_order_relaxed); ++k) {
                const std::uint64_t key = 2 * (batch * kBatch + k);
                const Element& from = byArea(mix(key));
                const Element& to = byArea(mix(key + 1));
                const int a = m.position[std::size_t(from.polygon)], b = m.position[std::size_t(to.polygon)];
                if (a < 0 || b < 0 || a == b) continue;
                const Vec3 d = to.centroid - from.centroid;
                if (glm::dot(from.normal, d) <= 0.0 || glm::dot(to.normal, d) >= 0.0) continue;  // they face away
                const Vec3 origin = from.centroid + from.normal * rays->offset();
                const Vec3 target = to.centroid + to.normal * rays->offset();
                const std::array<float, 3> o = rays->toLocal(origin), t = rays->toLocal(target);
                RTCRayHit hit{};
                hit.ray.org_x = o[0], hit.ray.org_y = o[1], hit.ray.org_z = o[2];
                hit.ray.dir_x = t[0] - o[0], hit.ray.dir_y = t[1] - o[1], hit.ray.dir_z = t[2] - o[2];
                hit.ray.tnear = 0.0f;
                hit.ray.tfar = 0.999f;  // short of the target's own surface
                hit.ray.mask = 0xFFFFFFFFu;
                hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(rays->handle(), &ray_context, &hit);
                ++here;
                if (hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
                const int c = m.position[std::size_t(m.mesh.elements[std::size_t(rays->elementOf(hit.hit.primID))].polygon)];
                if (c >= 0 && m.confirms(std::size_t(a), std::size_t(b), std::size_t(c)))
                    record(std::size_t(a), std::size_t(b), std::size_t(c), true);
            }
            cast += here;
        });
        out.rays = cast.load();
    }

    // 2. The rows, each unordered pair once, until one pair is blocked either way.
    if (!found.load()) {
        std::atomic<std::size_t> facing_pairs{0}, rows_done{0};
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 8), [&](const tbb::blocked_range<std::size_t>& rows) {
            std::vector<std::uint32_t>& last = m.lastBlockers();
            std::size_t facing = 0;
            for (std::size_t a = rows.begin(); a != rows.end() && !found.load(std::memory_order_relaxed); ++a) {
                if (context) context->throwIfCancelled();
                RecentBlockers recent;
                const Patch& P = m.patches[a];
                m.tree->forEachFrom(a + 1, P.normal, P.anchor, 0.5 * m.eps, [&](std::size_t b) {
                    const Impl::Answer answer = m.test(a, b, Impl::Want::Either, recent, last);
                    if (answer.facing) facing += 2 * answer.pairs;
                    if (answer.forward || answer.back) record(a, b, answer.blocker, false);
                    return found.load(std::memory_order_relaxed);
                });
            }
            facing_pairs += facing;
            const std::size_t done = rows_done += rows.size();
            if (context) context->report("occlusion", 0.95 * double(done) / double(std::max<std::size_t>(count, 1)));
        });
        if (!found.load()) {
            out.complete = true;
            out.facing_pairs = facing_pairs.load();
        }
    }
    out.possibly_blocked = found.load();
    if (context) context->report("occlusion", 1.0);
    return out;
}

OcclusionSummary OcclusionAnalysis::summary(const RunContext* context) const {
    Impl& m = *impl_;
    const std::size_t count = m.patches.size();
    OcclusionSummary summary;
    summary.polygon_pair_blocked.assign(m.mesh.polygons.size(), std::vector<bool>(m.mesh.polygons.size(), false));
    // Each unordered pair {P, Q} is looked at once, by the row of whichever comes first in the
    // tree's order; the answer for (Q, P) is kept in P's row of `behind` (by position in that
    // order) and moved to Q's row at the end, so that each task writes only its own rows.
    BitMatrix behind(count);
    std::atomic<std::size_t> facing_pairs{0}, possibly_blocked{0}, rows_done{0};
    if (context) context->report("occlusion", 0.0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 8), [&](const tbb::blocked_range<std::size_t>& rows) {
        std::vector<std::uint32_t>& last = m.lastBlockers();
        std::size_t facing = 0, blocked = 0;
        for (std::size_t a = rows.begin(); a != rows.end(); ++a) {
            if (context) context->throwIfCancelled();
            const Patch& P = m.patches[a];
            std::vector<bool>& row = summary.polygon_pair_blocked[std::size_t(P.polygon)];
            RecentBlockers recent;
            // The patches after P in the tree's order; subtrees wholly behind P's plane skipped.
            m.tree->forEachFrom(a + 1, P.normal, P.anchor, 0.5 * m.eps, [&](std::size_t b) {
                const Impl::Answer answer = m.test(a, b, Impl::Want::Both, recent, last);
                if (!answer.facing) return false;
                facing += 2 * answer.pairs;
                if (answer.forward) {
                    blocked += answer.pairs;
                    row[std::size_t(m.patches[b].polygon)] = true;
                }
                if (answer.back) {
                    blocked += answer.pairs;
                    behind.set(a, b);
                }
                return false;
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
            std::vector<bool>& row = summary.polygon_pair_blocked[std::size_t(m.patches[b].polygon)];
            behind.forEachInRow(b, [&](std::size_t a) { row[std::size_t(m.patches[a].polygon)] = true; });
        }
    });
    summary.facing_pairs = facing_pairs;
    summary.possibly_blocked = possibly_blocked;
    if (context) context->report("occlusion", 1.0);
    return summary;
}

OcclusionSummary analyseOcclusion(const Mesh& mesh, const RunContext* context) {
    return OcclusionAnalysis(mesh).summary(context);
}

}  // namespace rad
