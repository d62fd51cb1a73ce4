// The driver runs the pipeline: mesh -> form factors -> solve. It owns the iteration loop,
// the tolerance, the timing and the snapshot history, so a solver kernel only says how to
// take one step. It caches: changing the solver keeps the mesh and the form factors;
// changing the form-factor kernel keeps the mesh.
//
// Snapshots are immutable and shared: observers receive each one on the solver's thread,
// and any other thread may read latest() or history() at any time without blocking the
// solver for longer than a pointer copy.
#pragma once

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "core/effects.h"
#include "core/services.h"
#include "core/stages.h"

namespace rad {

// The kernels used when neither the command line nor the scene file names one: the one place
// the driver, the `radiosity` command and the sandbox take them from. Chosen by the shipped
// Cornell-box study (studies/cornell_box.json, docs/study/): see the README's "Defaults".
struct DefaultKernels {
    static constexpr const char* mesher = "uniform";
    static constexpr const char* form_factors = "hemicube";
    static constexpr const char* solver = "southwell";
};

struct Snapshot {
    long iteration = 0;
    double time_s = 0.0;  // since the solve began
    double residual = 0.0;
    double unshot_power = std::numeric_limits<double>::quiet_NaN();
    long last_element = -1;
    std::vector<Rgb> radiosity;
    std::vector<Rgb> unshot;    // shooting solvers
    std::vector<Rgb> residual_per_element;  // where the solver keeps it
    std::vector<Rgb> standard_error;        // stochastic solvers' estimate of B's standard error
    std::vector<Rgb> display_radiosity;     // what the views show when the solver has a display-only term (else empty: B)
    // The mesh the values belong to (shared, immutable): a run that refines its mesh
    // has snapshots of several meshes, and every view draws the one its snapshot holds.
    std::shared_ptr<const Mesh> mesh;
};

struct ConvergenceRecord {
    long iteration;
    double time_s;
    double residual;
    double unshot_power;  // NaN for gathering solvers
};

// A kernel chosen for a stage: its registry entry and its checked parameters.
template <class Interface>
struct StageChoice {
    const KernelEntry<Interface>* entry = nullptr;
    Params params;
    std::string spec() const;       // NAME:key=value,... with every parameter
    std::string shortSpec() const;  // the same with only the parameters not at their defaults
};

struct DriverOptions {
    std::uint64_t seed = 1;
    int threads = 0;              // 0: every core
    long snapshot_every = 1;      // keep iterations 0, K, 2K, ... and the last
    std::size_t history_capacity = 512;  // snapshots kept in memory (thinned when full)
    // Bytes the snapshot history may hold (historyBytes: its vectors and the meshes only it keeps
    // alive), thinned as for history_capacity when over; 0: a quarter of the memory budget.
    double history_bytes = 0;
    double memory_budget_bytes = 0;      // 0: half the physical memory
};

struct StageTimes {
    double mesh_s = 0, form_factors_s = 0, solve_s = 0;
    double analysis_s = 0;  // the scene analysis (effects(): its occlusion answer included), refinements' added
};

// One refinement of the mesh during a run (Mesher::refine).
struct RefinementRecord {
    long iteration = 0;             // the solve's iteration count when it happened
    std::size_t elements_before = 0, elements_after = 0;
    double mesh_s = 0.0;            // time to refine
    double form_factors_s = 0.0;    // time for the new mesh's form factors (rows needed up front)
};

struct SolveSummary {
    long iterations = 0;
    bool converged = false;
    double residual = 0;
    double tolerance = 0;
    long max_iterations = 0;
};

// How a solve goes on after a live edit (Driver::editSurface, moveSurface; driver_edits.cpp).
enum class EditContinuation {
    NotBegun,     // no solve yet: the next one starts on the edited scene
    Incremental,  // a shooting solver goes on, its unshot radiosity changed by the edit (traits.incremental)
    WarmStart,    // a gathering solver starts again from the current B (traits.warm_start)
    Restarted,    // the solve began again from B = E (any other solver, or nothing left to iterate)
    Scaled,       // the only emitting surface's emission changed: B (and dB) scaled by E' / E, nothing to shoot
};
const char* continuationName(EditContinuation how);

struct EditRecord {
    long iteration = 0;                // the solve's iteration count when the edit was made
    std::string what;                  // e.g. "light: emission (1, 1, 1)"
    EditContinuation how = EditContinuation::NotBegun;
    std::size_t rows_recomputed = 0;   // rows of F computed again (a moved surface's)
    double seconds = 0.0;              // the edit itself: new mesh, rows, the residual's change
};

// Parse and check "NAME:key=value,..." against a stage's registry; `context` names where
// the text came from for error messages.
template <class Interface>
StageChoice<Interface> chooseKernel(const std::string& text, const std::string& context);

class Driver {
public:
    using Observer = std::function<void(const std::shared_ptr<const Snapshot>&)>;

    Driver(std::shared_ptr<const Scene> scene, DriverOptions options, RunContext context);

    void setMesher(StageChoice<Mesher> choice);
    void setFormFactors(StageChoice<FormFactorKernel> choice);
    void setSolver(StageChoice<Solver> choice);
    const StageChoice<Mesher>& mesher() const { return mesher_; }
    const StageChoice<FormFactorKernel>& formFactorKernel() const { return form_factors_; }
    const StageChoice<Solver>& solver() const { return solver_; }

    // Each runs its stage (and those before it) if not cached.
    const Mesh& mesh();
    std::shared_ptr<const Mesh> sharedMesh() { mesh(); return mesh_; }
    // Rays and the occlusion analysis over the mesh, shared by every stage (core/services.h).
    SceneServices& services();
    // What the scene needs simulated, and why (core/effects.h); cached with the mesh.
    const Effects& effects();
    // Is anything possibly blocked? (Stops at the first blocked pair; progress "occlusion".)
    const SceneOcclusion& sceneOcclusion();
    // The occlusion analysis, its pair table made row by row as it is read (core/occlusion.h).
    const OcclusionAnalysis& occlusion();
    FormFactorMatrix& formFactors();
    // The matrix if the run made one (null for a method that stores no F, or before the solve).
    FormFactorMatrix* builtFormFactors() const { return ff_matrix_.get(); }
    // The mesher's error estimate of a solution on one of its meshes (Mesher::errorEstimate; empty: none).
    std::vector<double> mesherErrorEstimate(const Mesh& mesh, const std::vector<Rgb>& radiosity) {
        this->mesh();
        return mesher_instance_->errorEstimate(mesh, radiosity);
    }
    // The refinements of this solve, in order (empty: the mesh stayed as built).
    const std::vector<RefinementRecord>& refinements() const { return refinements_; }

    // Whole solve: init, then steps until converged or max_iterations. Throws
    // NumericalError on non-finite values or divergence, Cancelled on cancel.
    SolveSummary solve();
    // Stepwise control (the sandbox's Step button): begin, then advance.
    void beginSolve();
    bool advance(long steps);  // false once finished
    bool finished() const { return finished_; }
    SolveSummary summary() const { return summary_; }
    // The solver's own statistics of the last solve (Solver::statistics; empty before one).
    nlohmann::json solverStatistics() const {
        return solver_instance_ ? solver_instance_->statistics() : nlohmann::json::object();
    }
    // Solver::interactions of the latest snapshot's element (hierarchical links); not while advance() runs.
    std::vector<Interaction> interactions(std::size_t element) const {
        return solver_instance_ ? solver_instance_->interactions(element) : std::vector<Interaction>{};
    }

    // ---- Live edits (issue 11, point 5; driver_edits.cpp) ----------------------------------
    // While a solve runs (between advance() calls) or after it finished. The scene and the mesh
    // are replaced by edited copies (the old mesh lives on in the snapshots that hold it) and the
    // solve goes on as the returned EditContinuation says; advance() then reconverges.
    // UserError for an unknown surface or a value out of range.
    int surfaceIndex(const std::string& name) const;
    EditContinuation editSurface(int surface, std::optional<Rgb> emission, std::optional<Rgb> reflectance);
    // Moves every element of the surface by `offset`: its own rows of F are computed again, its
    // column in the other computed rows patched by reciprocity (F_kj = F_jk A_j / A_k), and the
    // services (rays, occlusion) and the form-factor kernel rebuilt for the new geometry.
    EditContinuation moveSurface(int surface, const Vec3& offset);
    const std::vector<EditRecord>& edits() const { return edits_; }  // of the current solve

    void addObserver(Observer observer) { observers_.push_back(std::move(observer)); }
    std::shared_ptr<const Snapshot> latest() const;
    std::vector<std::shared_ptr<const Snapshot>> history() const;
    double historyBytes() const;       // of history(), as historyBytes() below counts them
    double historyByteBound() const;   // options().history_bytes, or a quarter of the memory budget
    const std::vector<ConvergenceRecord>& convergence() const { return convergence_; }

    const StageTimes& times() const { return times_; }
    const Scene& scene() const { return *scene_; }
    const DriverOptions& options() const { return options_; }
    RunContext& context() { return context_; }
    double memoryBudget() const;
    // Before meshing: the mesher's predicted element count against the memory budget (the mesh
    // itself, and a dense form-factor matrix when `with_form_factors`); a UserError naming the
    // scene's size, the predicted elements and memory, and a max_edge that fits.
    void checkPredictedSize(bool with_form_factors) const;
    static constexpr double kMeshBytesPerElement = 400.0;  // element, points and the weld map while building

private:
    void checkMemory(std::size_t n) const;
    // The memory guard's advice for a mesh of n elements when `fits` elements fit: the max_edge,
    // or for the uniform mesher's max_edge = 0 the elements target, that gives a mesh that fits.
    std::string coarserMeshAdvice(double n, double fits) const;
    // Bytes of form factors the chosen solver stores for n elements (its traits decide).
    double formFactorBytes(std::size_t n) const;
    void record(bool force_snapshot);
    // Asks the mesher for a finer mesh; if it gives one, moves the solve onto it (new rows,
    // the parents' values as the starting guess) and returns true.
    bool refineMesh();
    // A system over the current mesh and the matrix the solver's traits ask for (rows computed
    // up front for AllRows).
    void buildSystem(bool trivial);
    // After an edit replaced mesh_ (and for a move the matrix): go on as the solver's traits say,
    // dB and B of an incremental solver changed by `residual_change` (empty: none).
    EditContinuation continueAfterEdit(bool begun, const std::vector<Rgb>& residual_change, EditRecord record,
                                       std::chrono::steady_clock::time_point start);
    bool solveBegunOnMesh() const;  // a solve of the current mesh exists to go on from
    // Installs edited copies of the scene and the mesh, keeping alive the mesh the services and
    // F refer to.
    void replaceSceneAndMesh(Scene scene, Mesh mesh);

    std::shared_ptr<const Scene> scene_;
    DriverOptions options_;
    RunContext context_;
    StageChoice<Mesher> mesher_;
    StageChoice<FormFactorKernel> form_factors_;
    StageChoice<Solver> solver_;

    std::shared_ptr<const Mesh> mesh_;
    std::unique_ptr<Mesher> mesher_instance_;  // kept for refine()
    std::vector<RefinementRecord> refinements_;
    bool refining_ = false;
    double not_solving_s_ = 0.0;  // of the solve's wall time: rows on demand, refinements (mesh and rows)
    std::unique_ptr<SceneServices> services_;
    std::optional<Effects> effects_;
    std::shared_ptr<FormFactorKernel> ff_kernel_;
    std::unique_ptr<FormFactorMatrix> ff_matrix_;
    bool all_rows_ = false;

    std::unique_ptr<Solver> solver_instance_;
    std::unique_ptr<RadiositySystem> system_;
    SolverState state_;
    long iteration_ = 0;
    double initial_residual_ = 0;
    bool finished_ = true;
    SolveSummary summary_;
    std::chrono::steady_clock::time_point solve_start_;
    double ff_seconds_before_solve_ = 0;

    std::vector<Observer> observers_;
    std::vector<ConvergenceRecord> convergence_;
    mutable std::mutex history_mutex_;
    std::deque<std::shared_ptr<const Snapshot>> history_;
    long history_stride_ = 1;
    double history_bytes_ = 0.0;  // historyBytes(history_), kept as snapshots come and go
    std::shared_ptr<const Snapshot> latest_;
    StageTimes times_;
    std::unique_ptr<tbb::task_arena> arena_;
    // Live edits: the mesh the services and F were built on (kept alive after an edit replaced
    // mesh_ with a copy of the same geometry), and the edits of the current solve.
    std::shared_ptr<const Mesh> geometry_mesh_;
    std::vector<EditRecord> edits_;
};

// Bytes a snapshot history holds: each snapshot's vectors, and each mesh it refers to once
// (a refined run keeps its older meshes alive through its snapshots).
double historyBytes(const std::vector<std::shared_ptr<const Snapshot>>& history);
double meshBytes(const Mesh& mesh);  // the mesh's vectors (elements, points, polygons), approximately

// Peak resident memory of this process, bytes (VmHWM).
double peakMemoryBytes();
double physicalMemoryBytes();

}  // namespace rad
