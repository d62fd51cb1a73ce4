// Which pairs of elements might hide each other behind a third surface? A conservative
// test on the input polygons the elements were cut from: polygon R can block a segment
// from polygon P to polygon Q only if
//   - P and Q are not both on one side of R's plane (a segment cannot cross it; reaching
//     less than 0.5% of the scene's size across it counts as one side), and
//   - some part of R lies strictly in front of both P's and Q's planes (every segment
//     between their front sides does), inside the box around P and Q.
// A convex room has no possibly blocked pairs at all; the Cornell box's blocks make many.
// Used to warn when an occlusion-blind kernel (`exact`) meets a scene with occluders,
// and by scene analysis to skip visibility where nothing can block.
//
// Cost of the whole table: each unordered pair of polygons is checked for facing once (N^2 / 2 cheap tests,
// whole subtrees of the hierarchy behind the row's plane skipped). A facing pair whose corners
// all lie within 2 * graze of each other needs no search: no plane has them on both sides by
// more than graze. Otherwise the last blockers found are tried first (in this row, then the
// one a search last found for the same Q), then only the polygons a bounding-volume hierarchy
// over the polygons' boxes finds inside the pair's box and in front of both planes get the
// exact test, for both directions of the pair in one search (the cheap rejections are the
// same both ways; the clip is done in each direction's order), which stops once both have a
// blocker. Each row writes only its own words (the answers for (Q, P) go to a bit matrix by
// P's row, transposed at the end): no atomic operation per pair. Patches and corners are
// stored in the hierarchy's order. The result is the same as testing every third polygon
// (tests/test_occlusion.cpp): the 6,324-triangle teapot box takes about 1 s of CPU, Lucy's box
// (33,343 polygons) 22-29 s of CPU (was 30-38 s before the atomics went, on the same shared
// machine), where testing every third polygon took minutes and most of an hour. Rows run in
// parallel, report progress as "occlusion" and stop when the run is cancelled.
//
// Three questions, each at its own cost (OcclusionAnalysis; the setup, patches and tree,
// is O(N log N) time and O(N) memory):
//   sceneLevel():   is any pair possibly blocked? Stops at the first blocked pair found.
//                   With an Embree scene of the mesh, rays between element centroids come
//                   first: a ray that hits polygon R between P and Q proposes (P, Q, R),
//                   and the pair's exact test above confirms it, so the answer is the
//                   table's whatever the rays find. Then the rows, in parallel, until one
//                   pair is blocked; only a scene with no blocked pair is scanned whole
//                   (and then counts its facing pairs, as the full table does).
//   mayBeBlocked(): one entry of the table; its row (P against every Q, the forward test
//                   alone) is computed on first use and kept, N bits, thread-safe: only
//                   the rows a kernel reads are ever made.
//   summary():      the whole table with its counts, both directions of a pair in one
//                   search (tests, benchmarks, the teaching tools).
// What a kernel asks of it is a trait of its registry entry (OcclusionUse, core/stages.h).
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "core/types.h"

namespace rad {

struct OcclusionSummary {
    std::size_t facing_pairs = 0;    // ordered element pairs (i, j) whose fronts face each other
    std::size_t possibly_blocked = 0;  // of those, pairs some third surface might block
    // Per pair of input polygons (Mesh::polygons): might a third surface block them?
    std::vector<std::vector<bool>> polygon_pair_blocked;
    bool mayBeBlocked(int polygon_a, int polygon_b) const {
        return polygon_pair_blocked[std::size_t(polygon_a)][std::size_t(polygon_b)];
    }
};

// The scene-level answer: can some third surface come between two facing others?
struct SceneOcclusion {
    bool possibly_blocked = false;
    // Every pair was looked at: always when nothing is blocked (the answer needs them all).
    bool complete = false;
    std::size_t facing_pairs = 0;  // ordered facing element pairs; counted only when complete
    // The first blocked pair found (input polygons a -> b or b -> a) and its blocker; which
    // one is first depends on the threads' timing, so it is for diagnostics, not for output.
    int polygon_a = -1, polygon_b = -1, blocker = -1;
    bool found_by_ray = false;
    std::size_t rays = 0;  // rays cast before the answer
};

struct RunContext;   // core/context.h
class EmbreeScene;   // formfactors/embree_scene.h

class OcclusionAnalysis {
public:
    // Keeps a reference to the mesh (its elements, for the rays), which must outlive it.
    explicit OcclusionAnalysis(const Mesh& mesh);
    ~OcclusionAnalysis();
    OcclusionAnalysis(const OcclusionAnalysis&) = delete;
    OcclusionAnalysis& operator=(const OcclusionAnalysis&) = delete;

    // With a context: progress ("occlusion", fraction of rows) and cancellation (throws
    // Cancelled). `rays`: an Embree scene of the same mesh, tried first (may be null).
    // Computed on the first call and kept (thread-safe; a cancelled call keeps nothing).
    const SceneOcclusion& sceneLevel(const RunContext* context = nullptr, const EmbreeScene* rays = nullptr) const;
    // Might a third surface block some segment from polygon a to polygon b? (Thread-safe;
    // computes a's row on first use.)
    bool mayBeBlocked(int polygon_a, int polygon_b) const;
    // Does polygon a have any possibly blocked partner? (Its row, as above.)
    bool anyBlockedFrom(int polygon_a) const;
    std::size_t rowsComputed() const;  // rows made so far (statistics, tests)
    double bytes() const;              // memory held now: the setup and the rows made
    // The whole table, both directions of each pair in one search; progress and cancellation as above.
    OcclusionSummary summary(const RunContext* context = nullptr) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The whole table at once: OcclusionAnalysis(mesh).summary(context).
OcclusionSummary analyseOcclusion(const Mesh& mesh, const RunContext* context = nullptr);

}  // namespace rad
