// Builds a Mesh element by element: welds points of one surface that coincide where its
// polygons meet without a crease (their planes within kCreaseDegrees), so that vertex
// averaging (Gouraud display) smooths across the polygons of a wall but not around the
// edges of a block, nor across corners; and fills in each element's area, centroid, normal
// and material.
#pragma once

#include <map>
#include <tuple>

#include "core/stages.h"

namespace rad {

class MeshBuilder {
public:
    explicit MeshBuilder(const Scene& scene);
    static constexpr double kCreaseDegrees = 30.0;
    // The point at `position` on input polygon `polygon`, shared with an earlier one within
    // `weld` on the same surface whose polygon's plane is within the crease angle.
    int point(int polygon, const Vec3& position);
    // An element with these points (counter-clockwise), cut from input polygon `polygon`.
    void element(const std::vector<int>& vertex_ids, int polygon);
    Mesh finish() { return std::move(mesh_); }

private:
    const Scene& scene_;
    Mesh mesh_;
    double weld_;
    std::vector<Vec3> polygon_normals_;
    // (surface, quantised position) -> the points there, with the normal of the polygon that made each.
    std::map<std::tuple<int, long long, long long, long long>, std::vector<std::pair<int, Vec3>>> welded_;
};

}  // namespace rad
