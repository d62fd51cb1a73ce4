// The conformance properties of a form-factor kernel (`radiosity check form-factors:NAME`,
// tests/test_conformance.cpp over every registered kernel):
//
//   valid rows       every F_ij finite, in [0, 1], F_ii = 0 (planar elements do not see themselves)
//   row sums         closed unit box, 96 elements: every sum_j F_ij = 1 within 1% (a randomised
//                    kernel: the rows' means over 8 seeds)
//   reciprocity      surface totals A_S F_ST = A_T F_TS within 2%
//   parallel squares unit squares 1 apart: F = 0.1998 (Howell C-11) within 2%
//   perpendicular    unit squares sharing an edge: F = 0.2000 (Howell C-14) within 2%
//   blocker          a plate between the parallel squares: F = 0 (kernels that see occluders)
//   deterministic    the same seed gives the same rows on 1 and 2 threads
//   statistics       randomised kernels (rows change with the seed): the spread over 128 seeds
//                    falling as 1 / sqrt(samples) when `samples` is 4x (an F test on the two
//                    variances, 4 standard deviations of its log). Their reciprocity and
//                    analytic pairs are judged on the mean of 8 seeds: within 4 standard errors
//                    (+2% for reciprocity, +1% for the pairs' mesh) of the exact value
//
// The bars (1%, 2%) are the check's, for surface totals on meshes of 0.2 to 0.25 elements: the
// shipped kernels meet them (hemicube's +19.8% proximity error is on whole squares, not here).
// The exact values are closed forms computed here, never the kernel's output.
#pragma once

#include <string>

#include "conformance/report.h"

namespace rad::conformance {

CheckReport checkFormFactors(const std::string& spec);

}  // namespace rad::conformance
