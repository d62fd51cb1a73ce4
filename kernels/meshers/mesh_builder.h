// Builds a Mesh element by element: welds points of one surface that coincide (so vertex
// averaging smooths across polygons of a surface but not across corners) and fills in
// each element's area, centroid, normal and material.
#pragma once

#include <map>
#include <tuple>

#include "core/stages.h"

namespace rad {

class MeshBuilder {
public:
    explicit MeshBuilder(const Scene& scene);
    // The point at `position` on `surface`, shared with an earlier one within `weld`.
    int point(int surface, const Vec3& position);
    // An element with these points (counter-clockwise), cut from input polygon `polygon`.
    void element(const std::vector<int>& vertex_ids, int polygon);
    Mesh finish() { return std::move(mesh_); }

private:
    const Scene& scene_;
    Mesh mesh_;
    double weld_;
    std::map<std::tuple<int, long long, long long, long long>, int> welded_;
};

}  // namespace rad
