// Support for the discontinuity mesher (not a kernel): a planar convex polygon cut by a line
// in its own plane, and cut again along a list of segments, so that no piece straddles any
// segment that crosses it.
//
// Points closer than `tolerance` to a cutting line count as lying on it: they go into both
// pieces and no new vertex is made beside them, so a cut never leaves a sliver thinner than
// the tolerance, and pieces tile their polygon exactly (the cut runs through such a vertex).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "core/types.h"

namespace rad {

// The line through a and b, in the plane of the polygon with unit normal `normal`.
struct PolygonSplit {
    bool split = false;                 // false: the line does not cross the polygon's interior
    std::vector<Vec3> left, right;      // both counter-clockwise like the input; left: dot(cross(normal, b - a), x - a) > 0
};
PolygonSplit splitConvexPolygon(const std::vector<Vec3>& polygon, const Vec3& normal, const Vec3& a,
                                const Vec3& b, double tolerance);

// The part of segment ab inside the convex polygon (its plane: unit normal `normal`), with
// `tolerance` of slack; nothing when that part is shorter than the tolerance.
std::optional<std::array<Vec3, 2>> clipSegmentToConvexPolygon(const std::vector<Vec3>& polygon, const Vec3& normal,
                                                              const Vec3& a, const Vec3& b, double tolerance);

// Does segment ab run through the polygon's interior (not only along its boundary, nor only
// touch it)? True when it overlaps the polygon by more than the tolerance and its line has
// vertices beyond the tolerance on both sides.
bool segmentCrossesInterior(const std::vector<Vec3>& polygon, const Vec3& normal, const Vec3& a, const Vec3& b,
                            double tolerance);

// Drops repeated vertices and vertices on the line of their neighbours (within `tolerance`);
// fewer than 3 left: empty.
std::vector<Vec3> removeCollinearVertices(const std::vector<Vec3>& polygon, double tolerance);

// Recursive split: start from the polygon; for each segment, every piece whose interior it
// crosses is cut in two by the segment's line. The pieces tile the polygon.
std::vector<std::vector<Vec3>> splitAlongSegments(const std::vector<Vec3>& polygon, const Vec3& normal,
                                                  const std::vector<std::array<Vec3, 2>>& segments, double tolerance);

}  // namespace rad
