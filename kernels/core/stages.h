// The three stage interfaces of classical radiosity (lecture, section 3):
//   1. Mesher:           scene polygons -> elements
//   2. FormFactorKernel: elements -> rows F_i* of the form-factor matrix
//   3. Solver:           B = E + diag(rho) F B, one step at a time
// Each kernel is one file under kernels/<stage>/, registered with one line.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/aligned.h"
#include "core/context.h"
#include "core/params.h"
#include "core/registry.h"
#include "core/types.h"

namespace rad {

// ---------------------------------------------------------------------------------------
// 1. Meshing
class Mesher {
public:
    static constexpr const char* kStage = "mesher";
    static constexpr const char* kReference = "uniform";
    virtual ~Mesher() = default;
    // Elements ordered by input polygon, then as the kernel documents.
    virtual Mesh build(const Scene& scene, const RunContext& context) = 0;
    // How many elements build() would make, known before making them (so that a mesh that
    // cannot fit in memory is refused instead of built); negative: the mesher cannot tell.
    virtual double predictElements(const Scene& scene) const { (void)scene; return -1.0; }

    // Meshes that follow the light: after a solve on `mesh` gave `radiosity`, a mesher may
    // return a finer mesh (each element's `parent` = the element of `mesh` it was cut from or
    // is), and the driver then computes the new rows and solves again, starting from the
    // parents' values. Nothing: the mesh is final (the default: a mesher that only builds).
    virtual std::optional<Mesh> refine(const Mesh& mesh, const std::vector<Rgb>& radiosity, const RunContext& context) {
        (void)mesh, (void)radiosity, (void)context;
        return std::nullopt;
    }
    // The mesher's estimate of each element's discretisation error (relative to its surface's
    // level), for the display; empty when the mesher has none.
    virtual std::vector<double> errorEstimate(const Mesh& mesh, const std::vector<Rgb>& radiosity) const {
        (void)mesh, (void)radiosity;
        return {};
    }
};

// ---------------------------------------------------------------------------------------
// What a kernel asks of the scene's occlusion analysis (core/occlusion.h), as registry data
// (a form-factor kernel's and a solver's traits): the driver makes only what is asked for.
enum class OcclusionUse {
    Nothing,     // reads none of it (rays of its own, or no visibility at all)
    SceneLevel,  // only whether anything can block at all: the driver answers, early
                 // (e.g. its warning that an occlusion-blind kernel meets occluders)
    Pairs,       // reads the per-pair table: the driver hands it the analysis (RunContext::
                 // occlusion, RadiositySystem::occlusion), whose rows are made as they are read
};

// ---------------------------------------------------------------------------------------
// 2. Form factors
struct FormFactorTraits {
    OcclusionUse occlusion = OcclusionUse::Nothing;
};

class FormFactorKernel {
public:
    using Traits = FormFactorTraits;  // a kernel declares `static constexpr FormFactorTraits kTraits{...}`
    static constexpr const char* kStage = "form-factor";
    static constexpr const char* kReference = "exact";
    virtual ~FormFactorKernel() = default;
    // Build whatever the rows need (acceleration structures); called once per mesh.
    virtual void prepare(const Mesh& mesh, const RunContext& context) { (void)mesh; (void)context; }
    // Row i: row[j] = F_ij for every element j (row arrives zeroed, row.size() == N).
    // Must be thread-safe after prepare(): rows are computed in parallel.
    virtual void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const = 0;
    // Does it see occluders? (`exact` does not; the driver warns when it matters.)
    virtual bool accountsForOcclusion() const = 0;
    // Statistics for run.json (e.g. fraction of rays absorbed by back faces).
    virtual nlohmann::json statistics() const { return nlohmann::json::object(); }
};

// The form-factor matrix as the solvers see it: rows on demand, computed once and kept.
// A solver that needs every row asks for computeAll() (parallel, with progress); a
// shooting solver asks only for the rows of the elements it shoots.
class FormFactorMatrix {
public:
    FormFactorMatrix(std::shared_ptr<const FormFactorKernel> kernel, const Mesh& mesh,
                     RunContext context);

    std::size_t size() const { return rows_.size(); }
    // Row i, computed on first use (thread-safe). Its data is 64-byte aligned and readable
    // up to paddedLength(size()), the padding zero, for the solvers' SIMD loops.
    std::span<const double> row(std::size_t i);
    double at(std::size_t i, std::size_t j) { return row(i)[j]; }
    // Every row (or those `wanted` says), in parallel; reports progress as "form factors".
    void computeAll(const std::function<bool(std::size_t)>& wanted = {});
    // The rows listed, in parallel (those already computed are skipped): a shooting solver
    // that meets a missing row asks for it together with the rows it will shoot next, so
    // rows on demand still use every core.
    void computeRows(std::span<const std::size_t> wanted);
    bool hasRow(std::size_t i) const { return ready_[i].load(std::memory_order_acquire); }
    std::size_t rowsComputed() const;
    double secondsComputing() const { return seconds_.load(); }
    const FormFactorKernel& kernel() const { return *kernel_; }
    // Live edits (Driver::moveSurface): take over the computed rows of `from`, a matrix of the
    // same elements before some of them moved, where keep(i) holds; the others are computed anew
    // on first use. Call before any row of this matrix is read.
    void adoptRows(FormFactorMatrix& from, const std::function<bool(std::size_t)>& keep);
    // F_ij := value in the computed row i (a moved element's column, patched by reciprocity);
    // not while row i is read.
    void setEntry(std::size_t i, std::size_t j, double value) { rows_[i][j] = value; }

    // Bytes a dense double matrix of n elements needs.
    static double denseBytes(std::size_t n) { return double(n) * double(n) * sizeof(double); }

private:
    void computeRowInto(std::size_t i);

    std::shared_ptr<const FormFactorKernel> kernel_;
    const Mesh& mesh_;
    RunContext context_;
    std::vector<AlignedVector<double>> rows_;
    std::unique_ptr<std::once_flag[]> once_;
    std::unique_ptr<std::atomic<bool>[]> ready_;
    std::atomic<std::size_t> computed_{0};
    std::atomic<double> seconds_{0.0};
};

// ---------------------------------------------------------------------------------------
// 3. Solvers
// What a solver needs and is, as registry data (KernelEntry::traits), so that the driver,
// the sandbox and the tests never construct a solver to ask, nor look for parameter names.
enum class FormFactorAccess {
    AllRows,       // gathers over every row of F: the driver computes them all before the solve
    RowsOnDemand,  // asks for the rows it needs (shooting): F is held, rows computed when asked
    None,          // stores no F (rays, links of its own): no matrix is made, none is budgeted
};
enum class ErrorModel {
    Converges,   // iterates to the tolerance (or is direct): |B - B*| <= |r| / (1 - rho_max)
    Stochastic,  // a Monte Carlo estimate: reports a standard error per element (SolverState)
};
struct SolverTraits {
    FormFactorAccess form_factors = FormFactorAccess::AllRows;
    bool shoots = false;   // keeps an unshot radiosity dB (progressive refinement)
    bool direct = false;   // finishes in one step
    ErrorModel error_model = ErrorModel::Converges;
    // After a mesh refinement, init() starts from the guess the driver puts in state.radiosity
    // (the parents' values); false: the driver hands it an empty state (a cold start).
    bool warm_start = false;
    // A live edit (Driver::editSurface, moveSurface) continues the solve: the driver adds the
    // change of the residual to the unshot radiosity dB (and B), which may make dB negative, and
    // calls Solver::resume(). false: the driver warm-starts (warm_start) or restarts the solve.
    bool incremental = false;
    OcclusionUse occlusion = OcclusionUse::Nothing;  // what it reads of the occlusion analysis
};

// The system B = E + diag(rho) F B, channel by channel (r, g, b), and what a solver may use
// to solve it: the form-factor matrix when its traits ask for one, the run's context (seed,
// threads, cancel) and the scene's shared services (rays, occlusion: core/services.h).
class SceneServices;
class OcclusionAnalysis;
struct RadiositySystem {
    const Mesh& mesh;
    FormFactorMatrix* matrix = nullptr;  // null when the solver's traits say FormFactorAccess::None
    bool full_computation = false;  // --effects all: skip no work (e.g. rows with rho = 0)
    bool grey = false;              // every rho and E grey: one channel is computed, then copied
    const RunContext* context = nullptr;
    SceneServices* services = nullptr;
    // The occlusion analysis' pair table, for a solver whose traits say OcclusionUse::Pairs.
    const OcclusionAnalysis* occlusion = nullptr;
    std::size_t size() const { return mesh.size(); }
    double area(std::size_t i) const { return mesh.elements[i].area; }
    const Rgb& emission(std::size_t i) const { return mesh.elements[i].emission; }
    const Rgb& reflectance(std::size_t i) const { return mesh.elements[i].reflectance; }
    // F, for the solvers that declared they need it.
    FormFactorMatrix& formFactors() const {
        if (!matrix) throw std::logic_error("this solver declared FormFactorAccess::None but asked for F");
        return *matrix;
    }
    const RunContext& run() const {
        static const RunContext none;
        return context ? *context : none;
    }
};

// What a solver works on. The driver copies it into immutable snapshots.
struct SolverState {
    std::vector<Rgb> radiosity;  // B
    std::vector<Rgb> unshot;     // dB, for shooting solvers (else empty)
    std::vector<Rgb> residual;   // r = E + rho F B - B where the solver keeps it (else empty)
    std::vector<Rgb> standard_error;  // stochastic solvers: the estimated standard error of B (else empty)
    double residual_norm = 0.0;  // sum_i A_i sum_c |r_ic| / sum_i A_i sum_c E_ic
    double unshot_power = std::numeric_limits<double>::quiet_NaN();  // sum_i A_i sum_c dB_ic
    long last_element = -1;      // the element shot or gathered in the last step (-1: all)
    // A solver that makes elements of its own (hierarchical: the leaves of its quadtrees) sets
    // this, and every per-element vector above then belongs to it; null: the system's mesh.
    std::shared_ptr<const Mesh> mesh;
    // What the views show instead of B, when the solver has a display-only estimate
    // (southwell:ambient=true: B + rho B_amb); empty: B. Never part of the solution.
    std::vector<Rgb> display_radiosity;
};

// What a method with links (hierarchical) says about one element of its solution, for the
// sandbox's links view and the lessons' figures: a patch it gathers energy from.
struct Interaction {
    std::vector<Vec3> source;   // the linked node's polygon
    int source_level = 0;       // its level in its quadtree (0: a root, an element of the input mesh)
    int receiver_level = 0;     // the level of the node holding the link (the element itself or an ancestor)
    double form_factor = 0.0;   // F of the link (visibility included)
};

class Solver {
public:
    static constexpr const char* kStage = "solver";
    static constexpr const char* kReference = "direct";
    using Traits = SolverTraits;  // a kernel declares `static constexpr SolverTraits kTraits{...}`
    virtual ~Solver() = default;
    // Iteration 0: B = E, and whatever else the solver keeps. Must set residual_norm.
    virtual void init(RadiositySystem& system, SolverState& state) = 0;
    // One iteration (a sweep, a row or a shot, as the kernel documents); must update
    // residual_norm (and unshot_power for shooting solvers).
    virtual void step(RadiositySystem& system, SolverState& state) = 0;
    // What the method did, for run.json (e.g. links and nodes, rays traced); empty: nothing to say.
    virtual nlohmann::json statistics() const { return nlohmann::json::object(); }
    // The links through which element `element` of the solution last published (state.mesh, or
    // the system's mesh) gathers; empty for methods without links. Not while step() runs.
    virtual std::vector<Interaction> interactions(std::size_t element) const { (void)element; return {}; }
    // After a live edit (traits.incremental): the driver changed the system and added the
    // residual's change to state.unshot and state.radiosity; update residual_norm and the rest.
    virtual void resume(RadiositySystem& system, SolverState& state) { (void)system, (void)state; }
    // Before anything is computed for `mesh` (the driver calls it ahead of the scene's occlusion
    // analysis, minutes on a large scene): throw UserError, in one line naming what to use
    // instead, for a mesh this method cannot hold. The default holds any mesh.
    virtual void checkFits(const Mesh& mesh, const RunContext& context) const { (void)mesh, (void)context; }
};

// The driver's loop limits, read from a solver's parameters (tolerance, max_iterations: see
// solvers/solver_support.h); a direct solver takes one step.
struct SolverLimits {
    double tolerance = 0.0;
    long max_iterations = 1000;
};
SolverLimits solverLimits(const KernelEntry<Solver>& entry, const Params& params);

}  // namespace rad

#define RAD_REGISTER_MESHER(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::Mesher, Class, Name, Summary, __VA_ARGS__)
#define RAD_REGISTER_FORM_FACTORS(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::FormFactorKernel, Class, Name, Summary, __VA_ARGS__)
#define RAD_REGISTER_SOLVER(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::Solver, Class, Name, Summary, __VA_ARGS__)
