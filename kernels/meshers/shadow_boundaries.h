// Support for the discontinuity mesher (not a kernel): the shadow boundaries that polygonal
// emitters and occluders cast on each receiver polygon, as segments in the receiver's plane.
//
//   D0 (contact): an edge of another polygon lying in the receiver's plane, inside it (a block
//       standing on the floor: its footprint). Radiosity itself may jump there.
//   EV: an emitter vertex v and an occluder edge e that is a silhouette edge seen from v (its
//       polygon has no neighbour across it, or the neighbour faces v the other way; neighbours
//       are found by welding edge endpoints). The edge, projected centrally from v onto the
//       receiver's plane (only its part between v's height and the plane), bounds the region
//       where v is hidden: a D1 (umbra / penumbra) or D2 boundary of B.
//   VE: an occluder vertex w (an endpoint of a silhouette edge) and an emitter edge: the edge
//       projected through w onto the receiver's plane.
// Each is clipped to the receiver polygon and kept only where it runs through its interior.
// Cost: receivers x emitter vertices (and edges) x occluder edges, no acceleration structure:
// meant for classroom scenes (the Cornell box: 22 polygons, 110 segments, milliseconds).
// The boundaries are conservative: an event hidden by another occluder is kept too (it only
// costs a split). Heckbert, "Discontinuity meshing for radiosity", EG Rendering Workshop 1992;
// Lischinski, Tampieri, Greenberg, "Discontinuity meshing for accurate radiosity", IEEE CG&A 1992.
#pragma once

#include <array>
#include <vector>

#include "core/context.h"
#include "core/types.h"

namespace rad {

enum class BoundaryKind { Contact, VertexEdge, EdgeVertex };  // D0, EV, VE

struct BoundarySegment {
    Vec3 a{0.0}, b{0.0};  // on the receiver, inside its polygon
    BoundaryKind kind = BoundaryKind::Contact;
    int occluder = -1;     // the polygon whose edge (D0, EV) or vertex (VE) made it
    int emitter = -1;      // the emitter polygon (EV, VE; -1 for D0)
};

struct ShadowBoundaryOptions {
    bool contact = true, vertex_edge = true, edge_vertex = true;
    // Lengths below this count as zero (points this close to a line lie on it); <= 0: 1e-9 of the
    // scene's diameter, MeshBuilder's weld distance, so that no cut makes two points it would merge.
    double tolerance = 0.0;
};

// For each polygon edge (polygon p, edge k from vertex k to k+1): the polygons across it, found by
// welding endpoints that lie within `weld` of each other (either direction).
std::vector<std::vector<std::vector<int>>> edgeNeighbours(const Scene& scene, double weld);

// The segments on every input polygon (indexed like scene.polygons), without duplicates; D0 first.
std::vector<std::vector<BoundarySegment>> shadowBoundaries(const Scene& scene, const ShadowBoundaryOptions& options,
                                                           const RunContext& context);

// The tolerance the options stand for on this scene.
double boundaryTolerance(const Scene& scene, const ShadowBoundaryOptions& options);

}  // namespace rad
