// One pipeline of the sandbox: a scene, a rad::Driver and the worker thread that runs it.
//
// The UI thread owns the Pipeline and calls its commands (run, step, pause, reset, change a
// kernel); the worker thread alone touches the Driver while it runs. Everything the views
// need is published by the worker under a mutex (status, convergence records) or read from
// the driver's own thread-safe snapshot history, so the UI polls once a frame and never
// blocks for longer than a copy.
//
// Changing a kernel cancels a running worker (the driver's CancelToken: rad::Cancelled is
// thrown from inside the stage), applies the change to the same Driver, and restarts if it
// was running. The Driver keeps what the change does not invalidate: a new solver reuses
// the mesh and the form factors; a new form-factor kernel reuses the mesh.
//
// Meshes that change during a run: a mesher that refines (rad::Mesher::refine, e.g.
// `adaptive`) makes the driver replace its mesh and its form-factor matrix inside advance().
// Meshes are shared and immutable: every snapshot holds the mesh its values belong to, so the
// views draw `snapshot->mesh` and an older mesh lives as long as a snapshot shows it. The matrix
// is not shared (the driver frees the old one): it is read through a FormFactorLease, a shared
// lock that the worker takes exclusively around each step, so that it cannot go while read.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/driver.h"

namespace sandbox {

// The three stage specs, NAME:key=value,... as the command line takes them.
struct PipelineSpec {
    std::string mesher, form_factors, solver;
};

// The convergence records of one solve, for the convergence view.
struct RunRecord {
    std::string label;  // "A: southwell:..." (pipeline label and solver spec)
    bool shooting = false;
    std::vector<rad::ConvergenceRecord> records;
    std::vector<rad::RefinementRecord> refinements;  // the mesh refinements of the solve, in order
};

// Read access to a pipeline's form-factor matrix and the mesh its rows belong to (the newest
// mesh). While a lease lives the worker cannot take a step, and so cannot replace the matrix
// (a refinement): keep it for the few lines that read rows, never across a pipeline command.
class FormFactorLease {
public:
    rad::FormFactorMatrix* get() const { return matrix_; }
    rad::FormFactorMatrix* operator->() const { return matrix_; }
    explicit operator bool() const { return matrix_ != nullptr; }
    const std::shared_ptr<const rad::Mesh>& mesh() const { return mesh_; }
    // The wait ran out (the worker is inside a long step: a refinement computing its rows).
    bool busy() const { return busy_; }

private:
    friend class Pipeline;
    std::shared_lock<std::shared_timed_mutex> lock_;
    bool busy_ = false;
    rad::FormFactorMatrix* matrix_ = nullptr;
    std::shared_ptr<const rad::Mesh> mesh_;
};

struct PipelineStatus {
    bool running = false;      // a worker thread is active
    bool finished = false;     // the last solve converged or ran out of iterations
    bool stopped_at = false;   // paused at a stop iteration
    std::string stage;         // what the worker is doing ("mesh", "form factors", "solve")
    double stage_fraction = 0; // RunContext::progress of that stage
    std::string error;         // the last failure, one line
    std::vector<std::string> warnings;
    // The scene analysis (kernels/core/effects.h): what is simulated, and why.
    std::vector<std::pair<std::string, rad::EffectDecision>> effects;
    std::size_t elements = 0;  // of the newest mesh
    std::size_t refinements = 0;  // of the current solve
    long iteration = 0;
    double residual = 0;
    double unshot_power = 0;
    rad::StageTimes times;
    rad::SolveSummary summary;
    nlohmann::json solver_statistics = nlohmann::json::object();  // rad::Solver::statistics() of the current solve
    long mesh_generation = 0;  // bumps whenever the mesh is rebuilt or refined
    long ff_generation = 0;    // bumps whenever the form-factor matrix is rebuilt
    long solves = 0;           // solves begun (runs)
    double iterations_per_second = 0;  // measured over the last second
};

class Pipeline {
public:
    Pipeline(std::string label, std::shared_ptr<const rad::Scene> scene, const PipelineSpec& spec);
    ~Pipeline();
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;

    const std::string& label() const { return label_; }
    const rad::Scene& scene() const { return *scene_; }
    std::shared_ptr<const rad::Scene> scenePtr() const { return scene_; }

    // ---- Commands (UI thread) -----------------------------------------------------------
    void run();            // solve until finished, a stop iteration or pause
    void step(long steps); // advance this many iterations (begins a solve if needed)
    void pause();
    void reset();          // cancel, forget the solve (keeps mesh and form factors)
    // Kernel changes: cancel, apply, restart if it was running. Throw UserError on bad specs.
    void setMesher(const std::string& spec);
    void setFormFactors(const std::string& spec);
    void setSolver(const std::string& spec);
    void setScene(std::shared_ptr<const rad::Scene> scene);
    // Complete the form-factor matrix (every row) on the worker, e.g. for the heat map.
    void computeAllFormFactors();
    // Compute these rows of the form-factor matrix on a background thread of their own
    // (beside the worker: FormFactorMatrix::row is thread-safe, and rows already computed
    // return at once). A new request replaces the previous one; a kernel change, a new
    // scene or the destructor stop it first. `key` names the request (the form-factor view
    // passes the picked element) so that the UI can tell whose progress it sees.
    void computeRows(std::vector<std::size_t> rows, long key);
    struct RowsProgress {
        long key = -1;            // the request's key (-1: none yet)
        std::size_t done = 0, total = 0;
        bool running = false;
        long ff_generation = -1;  // the matrix the request was made for
    };
    RowsProgress rowsProgress() const;
    void setIterationsPerSecond(double rate) { rate_ = rate; }  // 0: as fast as possible
    double iterationsPerSecond() const { return rate_; }
    // Iterations at which a run pauses (the lecture's 1, 2, 24, 100); the run stops at the last.
    void setStopAt(std::vector<long> iterations);
    const std::vector<long>& stopAt() const { return stop_at_; }
    // Block until the worker is idle (scripted mode, export).
    void wait();
    // A plug-in is about to be reloaded (plugin_watch.h): cancel the worker, whose kernels may be
    // the plug-in's. Returns whether it was running or had a solve (what kernelsReloaded resumes).
    bool cancelForReload();
    // After the reload: choose the kernels of these stages again by their specs (the registry's
    // entries are the new library's), as a kernel change does (a new solver keeps the mesh and the
    // form factors), and run again if `run`.
    void kernelsReloaded(bool mesher, bool form_factors, bool solver, bool run);

    // ---- Live edits (rad::Driver::editSurface, moveSurface; issue 11, point 5) -------------
    // The worker stops between two steps (the solve is kept), the edit is made, and the solve
    // goes on from it, also after it had finished: the solution follows the edit. A solve not
    // begun yet just starts on the edited scene when run. Throws rad::UserError for a bad edit.
    void editSurface(int surface, std::optional<rad::Rgb> emission, std::optional<rad::Rgb> reflectance);
    void moveSurface(int surface, const rad::Vec3& offset);
    // The last edit's reconvergence, and the last cold solve's time to compare it with.
    struct EditTiming {
        bool any = false;         // an edit was made in this pipeline's current solve
        bool done = false;        // it has reconverged (else: so far)
        std::string what;         // the edit, e.g. "light: emission (30, 20, 10)"
        rad::EditContinuation how = rad::EditContinuation::NotBegun;
        long iterations = 0;      // since the edit
        double seconds = 0.0;     // wall clock from the edit (its own work included)
        // The last solve from B = E to the tolerance on this pipeline, solver time (rows of F
        // excluded): what a cold restart of the edited scene is estimated to take (-1: none yet).
        double cold_seconds = -1.0;
        long cold_iterations = 0;
    };
    EditTiming lastEdit() const;

    // ---- Polled by the UI ---------------------------------------------------------------
    PipelineStatus status() const;
    PipelineSpec spec() const;  // the specs in effect, every parameter spelt out
    // Snapshots of the current solve (empty before it begins, or after a kernel change).
    std::shared_ptr<const rad::Snapshot> latest() const;
    std::vector<std::shared_ptr<const rad::Snapshot>> history() const;
    // The same, and which solve they belong to (the index of runs(); -1 when a new solve was
    // beginning while they were read: ask again next frame).
    std::vector<std::shared_ptr<const rad::Snapshot>> history(long* solve) const;
    // Every solve of this pipeline in the session (the current one last); `version` bumps
    // when anything in them changed.
    std::vector<RunRecord> runs() const;
    long runsVersion() const { return runs_version_.load(); }
    // The newest mesh, once built (null before): the one the solve is on. A view shows the mesh
    // of its snapshot (Snapshot::mesh), which after a refinement may be an older one.
    std::shared_ptr<const rad::Mesh> mesh() const;
    // The form-factor matrix of the newest mesh (an empty lease before it is built). Its rows
    // may be read from any thread while the lease lives (FormFactorMatrix::row is thread-safe).
    // The UI passes a short `wait`: past it the lease is empty and busy() (try next frame).
    FormFactorLease formFactors(std::chrono::milliseconds wait = std::chrono::milliseconds::max()) const;
    // The links through which `element` of `mesh` gathers (rad::Driver::interactions: a
    // hierarchical solver's links; empty for methods without links). Asked only between two
    // steps: under the same lock as a lease (the worker cannot step meanwhile), and only while the
    // worker is in the solve loop or idle. Null when it cannot answer now (the worker is in
    // another stage, or the wait ran out: ask next frame) or when `mesh` is not the mesh of the
    // latest snapshot (element indices are that mesh's).
    std::optional<std::vector<rad::Interaction>> interactions(std::size_t element, const rad::Mesh* mesh,
                                                              std::chrono::milliseconds wait) const;

private:
    void start(long steps, bool complete_matrix);  // steps < 0: run
    void cancelAndJoin();
    void stopRows();  // stops and joins the rows thread
    void work(long steps, bool complete_matrix);
    void publishRecords();
    void publishMesh();  // the driver's newest mesh and matrix, after a refinement (worker)
    void stepLocked();   // one driver step, the matrix held exclusively (worker)
    void clearStageWarnings();
    template <class F>
    void reconfigure(F&& change);
    template <class F>
    void applyEdit(F&& edit);
    void updateEditTiming();  // worker: the reconvergence so far (under mutex_)

    std::string label_;
    std::shared_ptr<const rad::Scene> scene_;
    rad::CancelToken cancel_;
    std::unique_ptr<rad::Driver> driver_;
    std::thread worker_;
    std::atomic<bool> pause_requested_{false};
    std::atomic<bool> running_{false};
    std::atomic<double> rate_{0.0};
    std::vector<long> stop_at_;
    bool need_begin_ = true;  // the next run begins a new solve
    std::atomic<bool> history_valid_{false};
    std::shared_ptr<const rad::Mesh> mesh_;  // guarded by mutex_
    std::atomic<rad::FormFactorMatrix*> matrix_{nullptr};
    // Held shared by every FormFactorLease, exclusively by the worker around a step. The worker
    // lets waiting readers in first (the lock would otherwise prefer it, a step after a step).
    mutable std::shared_timed_mutex matrix_mutex_;
    mutable std::atomic<int> readers_waiting_{0};

    mutable std::mutex mutex_;  // guards status_, runs_
    PipelineStatus status_;
    std::vector<RunRecord> runs_;
    std::size_t records_published_ = 0;
    std::size_t refinements_before_ = 0;  // the driver's refinements of earlier solves on this mesher
    std::atomic<long> runs_version_{0};
    // Odd while a solve begins (the driver's history is replaced), even otherwise; the solves
    // begun are solve_sequence_ / 2. history(long*) reads it before and after the history.
    std::atomic<long> solve_sequence_{0};

    EditTiming edit_timing_;  // guarded by mutex_
    std::chrono::steady_clock::time_point edit_start_;
    long edit_iteration_ = 0;

    // The background rows of computeRows().
    std::thread rows_thread_;
    std::atomic<bool> rows_stop_{false}, rows_running_{false};
    std::atomic<std::size_t> rows_done_{0}, rows_total_{0};
    std::atomic<long> rows_key_{-1}, rows_generation_{-1};
};

}  // namespace sandbox
