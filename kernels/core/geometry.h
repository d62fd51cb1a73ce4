// Small polygon helpers shared by loaders, meshers and form-factor kernels.
#pragma once

#include <array>
#include <vector>

#include "core/types.h"

namespace rad {

// Newell's method: the area-weighted normal of a (possibly non-planar) polygon; its length
// is twice the area for a planar one.
Vec3 newellNormal(const std::vector<Vec3>& polygon);
double polygonArea(const std::vector<Vec3>& polygon);
Vec3 polygonUnitNormal(const std::vector<Vec3>& polygon);  // zero vector if degenerate
Vec3 polygonCentroid(const std::vector<Vec3>& polygon);    // area centroid (planar)

// Largest distance of a vertex from the polygon's best plane, divided by its diameter.
double nonPlanarity(const std::vector<Vec3>& polygon);
// True if every turn of the planar polygon goes the same way as its normal.
bool isConvex(const std::vector<Vec3>& polygon);
double polygonDiameter(const std::vector<Vec3>& polygon);
// True if some vertex of the polygon lies strictly in front of the plane through `point` with
// `normal`: dot(normal, v - point) > 0. Two one-sided polygons can exchange light (F > 0) only
// if each has a vertex in front of the other's plane.
bool anyVertexInFront(const std::vector<Vec3>& polygon, const Vec3& point, const Vec3& normal);

// Sutherland-Hodgman: the part of a convex polygon with dot(n, x - p) >= 0.
std::vector<Vec3> clipToHalfSpace(const std::vector<Vec3>& polygon, const Vec3& plane_point,
                                  const Vec3& plane_normal);

// Triangles (index triples) covering a simple planar polygon, by ear clipping; works for
// convex and non-convex polygons, keeps the orientation.
std::vector<std::array<int, 3>> triangulate(const std::vector<Vec3>& polygon);

}  // namespace rad
