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
// Cost: each unordered pair of polygons is checked for facing once (N^2 / 2 cheap tests,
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
#pragma once

#include <cstddef>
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

struct RunContext;  // core/context.h

// With a context: progress ("occlusion", fraction of rows) and cancellation (throws Cancelled).
OcclusionSummary analyseOcclusion(const Mesh& mesh, const RunContext* context = nullptr);

}  // namespace rad
