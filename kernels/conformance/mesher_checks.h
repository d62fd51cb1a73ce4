// The conformance properties of a mesher kernel (`radiosity check mesher:NAME`,
// tests/test_conformance.cpp over every registered mesher), on a closed 1 x 2 x 3 box and an open
// scene of a triangle, a pentagon, a sliver and a lit floor under a blocker:
//
//   valid elements   3 or more finite vertices, area > 0, surface, polygon, rho and E as the input's
//   area preserved   the elements of each polygon add up to its area; each element's area is its own
//   inside polygon   every element vertex lies in its polygon (plane and edges)
//   orientation      every element faces where its polygon faces (its vertices counter-clockwise)
//   conforming       a vertex lying inside a neighbour's edge (a T-vertex) is declared in Mesh::anchors
//   max_edge         every element edge <= max_edge, and halving max_edge multiplies the count by 2 to 8
//   deterministic    two builds give the same points and elements
//
// Every expected value is computed here from the input polygons, never from the mesher's output.
#pragma once

#include <string>

#include "conformance/report.h"

namespace rad::conformance {

// Runs every mesher property on `spec` (NAME or NAME:key=value,...); where the mesher has a
// max_edge parameter the check sets it. Throws UserError for an unknown kernel or a bad setting.
CheckReport checkMesher(const std::string& spec);

}  // namespace rad::conformance
