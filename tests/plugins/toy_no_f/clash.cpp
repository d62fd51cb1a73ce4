// The toy (version 3) that also registers `jacobi`, a name the program has: its reload is refused
// and the previous version stays (tests/sandbox/run_gui_plugins.sh reload).
#define TOY_VERSION 3
#include "on_the_fly_jacobi.cpp"

namespace {
[[maybe_unused]] const bool clash_registered = rad::registry<rad::Solver>().add(
    rad::makeKernelEntry<rad::Solver, OnTheFlyJacobi>("jacobi", "refused: the name exists", rad::iterativeSolverParams()));
}  // namespace
