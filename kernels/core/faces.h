// A surface's faces: its maximal connected sets of coplanar input polygons.
//
// A named surface can bend (a block is one surface of five faces, a statue one of thousands
// of triangles). An error averaged over a surface hides a face that is far off (a block's
// dark side against its lit top), so the error measure (accuracy/error_measure.h) and the
// reference (accuracy/reference.h) also work per face.
//
// Contract:
//   - two input polygons of one surface are in one face when a chain of polygons joins them
//     in which neighbours share a vertex (positions equal to within 1e-9 of the scene's
//     size) and lie in one plane as measured scenes are built (unit normals within 0.02 rad,
//     offsets within 1e-2 of the scene's size: the Cornell box's red wall, 3.2 mm out of
//     plane and split into two triangles by the loader, is one face);
//   - a surface of one face, or of more than kMaxFacesPerSurface faces (a tessellated curved
//     surface, where a "face" is one small triangle and says nothing a reader can find), has
//     a single face named like the surface;
//   - otherwise face k of surface S is named "S/+x" (or -x, +y, -y, +z, -z) by its normal's
//     dominant axis when that component exceeds 0.9, else "S/#k"; a name taken by an
//     earlier face of S gets "#k" appended;
//   - faces are ordered by surface, then by their first polygon; the result depends only on
//     the polygons and surfaces, never on threads.
#pragma once

#include <string>
#include <vector>

#include "core/types.h"

namespace rad {

struct Face {
    std::string name;
    int surface = 0;            // index into the scene's surfaces
    double area = 0.0;          // sum of its polygons' areas
    Vec3 normal{0.0};           // its polygons' area-weighted unit normal
    std::vector<int> polygons;  // indices into the input polygons, ascending
};

struct SurfaceFaces {
    std::vector<Face> faces;
    std::vector<int> face_of_polygon;  // per input polygon: its face
};

constexpr std::size_t kMaxFacesPerSurface = 32;

SurfaceFaces findFaces(const std::vector<Surface>& surfaces, const std::vector<InputPolygon>& polygons);

}  // namespace rad
