// What the uniform mesher (meshers/uniform.cpp) will do with a scene, known before it builds:
// the longest edge it uses and the elements that edge gives. For reports (`radiosity info`
// names the edge that max_edge = 0 resolves to) and for the memory guard's advice.
#pragma once

#include "core/params.h"
#include "core/types.h"

namespace rad {

// N(h): the elements of the uniform mesh of `scene` with longest edge h (exact, in double).
double uniformElementCount(const Scene& scene, double h);
// The edge the uniform mesher builds `scene` with: max_edge, or for max_edge = 0 the smallest
// edge whose mesh has at most `elements` elements (sqrt(area / elements) when the polygons
// whole already make more). `params` are the uniform mesher's (max_edge, and elements).
double uniformMeshEdge(const Scene& scene, const Params& params);

}  // namespace rad
