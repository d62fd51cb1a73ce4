// The conformance properties of a display kernel (`radiosity check display:NAME`,
// tests/test_conformance.cpp over every registered display). A display reconstructs B(x) at a
// point from one value per element (core/display.h); the check asks for it at every element's
// vertices, edge midpoints and points inside, on two scenes of its own:
//
//   furnace             closed unit cube, E = 1 and rho = 0.5 everywhere, meshed at 0.25, B = E / (1 - rho)
//                       = 2 on every element: a display whose values do not change with the seed
//                       (a reconstruction, as flat and gouraud) shows 2 at every point within 1e-12
//                       relative; a random one (final_gather) the mean over the points at least 0.1
//                       from the cube's edges within 4 standard errors of 2, its standard error below
//                       1% of it (power to see a 4% bias). Grey in, grey out: r = g = b at every point
//   within range        an open room (one wall missing, a two-sided plate inside, a light in the
//                       ceiling) with a varied solution B_i >= E_i: every value within the solution's
//                       [min, max] per channel (1e-12 relative slack), for the displays whose values do
//                       not change with the seed; skipped for a random one, which computes light of its
//                       own (one more bounce) and may leave that range
//   no NaN              every value on both scenes finite and >= 0
//   deterministic       the same seed and sample key give the same value: asked twice, in reverse
//                       order, and of a second instance prepared alike
//   thread-independent  the values asked on 4 threads at once are those asked on one
//
// The exact values are worked out here (B = E / (1 - rho)), never taken from a kernel.
#pragma once

#include <string>

#include "conformance/report.h"

namespace rad::conformance {

CheckReport checkDisplay(const std::string& spec);

}  // namespace rad::conformance
