// Comparing a student's kernel with the reference (issue 15): which stages of a pipeline run a
// plug-in's kernel (rad::pluginOf), the in-tree kernels that may stand in for it, the default
// one of each stage, and the difference between two pipelines' solutions.
//
// The difference is per element, the largest of the three channels: d_i = max_c |B_A,i,c - B_B,i,c|.
// It is defined only where both pipelines have the same mesh: the same mesher spec (every
// parameter spelt out) and the same element count; otherwise `message` says why not. Relative
// numbers divide by max B over the elements that do not emit (and the channels), the larger of
// the two solutions', so that they read the same whichever side is the reference. Not by the max
// over every element: that is the light's B = E, the same under any solver that keeps E and far
// above the lit surfaces' (Cornell box at max_edge 0.2: 55.9 against the brightest lit element's
// few units), and would hide an error of all the reflected light: a Jacobi that forgets rho makes
// the red wall 5x too bright, 0.056 of the light's B. Where every element emits, max B of all.
//
// Over a solve (the convergence chart), the two snapshot histories are matched by iteration: a
// direct solver's one solution stands against every snapshot of the other side; two iterative
// solvers are compared where both have a snapshot at the same iteration.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "pipeline.h"

namespace sandbox {

// The pipeline stages, in the order of PipelineSpec's fields.
inline constexpr int kStages = 3;
inline constexpr const char* kStageTitles[kStages] = {"mesher", "form factors", "solver"};

// NAME of "NAME:key=value,...".
std::string kernelName(const std::string& spec);
// The spec of stage `stage` (0 mesher, 1 form factors, 2 solver).
const std::string& stageSpec(const PipelineSpec& spec, int stage);
// For each stage: is its kernel a plug-in's?
std::array<bool, kStages> pluginStages(const PipelineSpec& spec);
// The kernels of a stage compiled into the program (plug-ins' left out), by name.
std::vector<std::string> inTreeKernels(int stage);
// The reference a plug-in of the stage is compared with by default: the solver `direct`, the
// mesher `uniform`, the form factors `exact` where nothing in the scene can block anything (the
// occlusion analysis of its polygons) and `hemicube` otherwise (exact ignores occlusion).
std::string defaultReference(int stage, const rad::Scene& scene);
// The kernel each plug-in stage of `spec` is compared with (empty for the other stages): `given`
// (a spec) for the stage that has a kernel of its name in the tree, the default for the others.
// UserError naming `context` when `spec` runs no plug-in's kernel, or when `given` names no in-tree
// kernel of a plug-in's stage.
std::array<std::string, kStages> referenceKernels(const PipelineSpec& spec, const std::string& given,
                                                  const rad::Scene& scene, const std::string& context);
// `spec` with each stage whose entry of `reference` is not empty replaced by that kernel spec.
PipelineSpec withReference(const PipelineSpec& spec, const std::array<std::string, kStages>& reference);

// One side's solution as the difference sees it.
struct Solution {
    const rad::Snapshot* snapshot = nullptr;
    const rad::Mesh* mesh = nullptr;  // the mesh the snapshot's values belong to
    std::string mesher;               // the pipeline's mesher spec
};

struct Difference {
    bool available = false;
    std::string message;              // why it is not available
    std::vector<double> per_element;  // max over RGB of |B_A - B_B|
    double max = 0, mean = 0;         // over elements
    double max_b = 0;                 // the larger of the two max B over the elements that do not emit
    double max_b_all = 0;             // the same over every element (the light's, usually)
    long max_element = -1;
    long iteration_a = -1, iteration_b = -1;
    double relativeMax() const { return max_b > 0 ? max / max_b : max; }
    double relativeMean() const { return max_b > 0 ? mean / max_b : mean; }
};
Difference differenceOf(const Solution& a, const Solution& b);

// One point of the chart's series: max_i d_i / max B (of the non-emitters) at a pair of matched snapshots.
struct DifferencePoint {
    long iteration = 0;  // the iterative side's (A's when both are)
    double time_s = 0;
    double relative = 0;
};
// `direct_a`, `direct_b`: the side's solver finishes in one step (SolverTraits::direct).
std::vector<DifferencePoint> differenceSeries(const std::vector<std::shared_ptr<const rad::Snapshot>>& a,
                                              const std::vector<std::shared_ptr<const rad::Snapshot>>& b,
                                              const std::string& mesher_a, const std::string& mesher_b,
                                              bool direct_a, bool direct_b);
// Whether a solver spec's kernel is direct (its declared traits).
bool isDirectSolver(const std::string& spec);

}  // namespace sandbox
