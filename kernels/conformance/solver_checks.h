// The conformance properties of a solver kernel, as a student reads them: each one is run on a
// scene whose answer is known independently of the code under test, and reported as PASS or
// FAIL with the numbers and one sentence on what the property means and what usually breaks it.
// `radiosity check solver:NAME` prints them; tests/test_conformance.cpp runs them over every
// registered solver, so a kernel in the tree and a student's plug-in meet the same bar.
//
//   furnace        closed box, every surface E and rho (0.6, 0.85, 0.97): B = E / (1 - rho) everywhere
//   cube room      unit cube, floor emits 1: the closed-form solution (Howell's catalogue F)
//   agrees with direct   |B - B_direct| <= |r| / (1 - rho_max), r recomputed by the check, on a
//                  room of unequal element areas and a black wall (rho = 0); a B that is the
//                  solution of B = E + rho F^T B (a gather of F_ji) fails, naming the transpose
//   energy identity      closed room, uniform rho: sum A B = sum A E / (1 - rho)
//   residual truthful    the residual the solver reports = E + rho F B - B recomputed from its B
//   converges      reaches the tolerance within 4 N ln(tol) / ln(rho) iterations
//   no NaN         every B of every run finite and not negative
//   deterministic  the same seed gives the same numbers on 1 and 2 threads
//
// Stochastic solvers (SolverTraits::error_model == Stochastic) are judged by their own standard
// errors: each value within 5 standard errors plus the bias of the power left unshot. Solvers
// whose solution lives on elements of their own (SolverState::mesh) are compared by the
// area-weighted mean of each surface.
//
// A property that could not be judged (every solve it needs threw) is NOT RUN; one whose bound,
// scaled by a large residual, is as wide as the value it bounds is INCONCLUSIVE ("the residual is
// too large to tell"); neither passes.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "conformance/report.h"

namespace rad::conformance {

struct CheckOptions {
    std::uint64_t seed = 1;
    // Called with the property being run and the fraction of the properties done.
    std::function<void(const std::string& property, double fraction)> progress;
};

// Runs every solver property on `spec` (NAME or NAME:key=value,...). The check sets the
// tolerance and max_iterations it needs where the kernel has them; other settings are kept.
// Throws UserError for an unknown kernel or a bad setting.
CheckReport checkSolver(const std::string& spec, const CheckOptions& options = {});

}  // namespace rad::conformance
