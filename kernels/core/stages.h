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
#include <span>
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
};

// ---------------------------------------------------------------------------------------
// 2. Form factors
class FormFactorKernel {
public:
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
// The linear system B = E + diag(rho) F B, channel by channel (r, g, b).
struct RadiositySystem {
    const Mesh& mesh;
    FormFactorMatrix& form_factors;
    bool full_computation = false;  // --effects all: skip no work (e.g. rows with rho = 0)
    bool grey = false;              // every rho and E grey: one channel is computed, then copied
    std::size_t size() const { return mesh.size(); }
    double area(std::size_t i) const { return mesh.elements[i].area; }
    const Rgb& emission(std::size_t i) const { return mesh.elements[i].emission; }
    const Rgb& reflectance(std::size_t i) const { return mesh.elements[i].reflectance; }
};

// What a solver works on. The driver copies it into immutable snapshots.
struct SolverState {
    std::vector<Rgb> radiosity;  // B
    std::vector<Rgb> unshot;     // dB, for shooting solvers (else empty)
    std::vector<Rgb> residual;   // r = E + rho F B - B where the solver keeps it (else empty)
    double residual_norm = 0.0;  // sum_i A_i sum_c |r_ic| / sum_i A_i sum_c E_ic
    double unshot_power = std::numeric_limits<double>::quiet_NaN();  // sum_i A_i sum_c dB_ic
    long last_element = -1;      // the element shot or gathered in the last step (-1: all)
};

class Solver {
public:
    static constexpr const char* kStage = "solver";
    static constexpr const char* kReference = "direct";
    virtual ~Solver() = default;
    // Iteration 0: B = E, and whatever else the solver keeps. Must set residual_norm.
    virtual void init(RadiositySystem& system, SolverState& state) = 0;
    // One iteration (a sweep, a row or a shot, as the kernel documents); must update
    // residual_norm (and unshot_power for shooting solvers).
    virtual void step(RadiositySystem& system, SolverState& state) = 0;
    // Does step() need every row of F (gathering), or only some (shooting)?
    virtual bool needsAllRows() const { return true; }
    // Direct solvers finish in one step.
    virtual bool isDirect() const { return false; }
};

}  // namespace rad

#define RAD_REGISTER_MESHER(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::Mesher, Class, Name, Summary, __VA_ARGS__)
#define RAD_REGISTER_FORM_FACTORS(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::FormFactorKernel, Class, Name, Summary, __VA_ARGS__)
#define RAD_REGISTER_SOLVER(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::Solver, Class, Name, Summary, __VA_ARGS__)
