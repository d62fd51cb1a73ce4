// The worker thread of a pipeline: runs the driver's stages and publishes what it did.
#include "pipeline.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace sandbox {

using Clock = std::chrono::steady_clock;

namespace {

// The worker yields the CPU to the window: on a machine with few cores the solver would
// otherwise take the time the UI (and llvmpipe's rasteriser threads) need to draw 30
// frames a second. Linux nice values are per thread; the UI thread keeps its own.
void lowerThisThreadsPriority() {
#ifdef __linux__
    setpriority(PRIO_PROCESS, id_t(syscall(SYS_gettid)), 10);
#endif
}

}  // namespace

Pipeline::Pipeline(std::string label, std::shared_ptr<const rad::Scene> scene, const PipelineSpec& spec)
    : label_(std::move(label)), scene_(std::move(scene)) {
    // Check every spec before anything starts: a bad one is the user's to fix.
    auto mesher = rad::chooseKernel<rad::Mesher>(spec.mesher, "mesher");
    auto form_factors = rad::chooseKernel<rad::FormFactorKernel>(spec.form_factors, "form factors");
    auto solver = rad::chooseKernel<rad::Solver>(spec.solver, "solver");
    setScene(scene_);
    driver_->setMesher(mesher);
    driver_->setFormFactors(form_factors);
    driver_->setSolver(solver);
}

Pipeline::~Pipeline() { cancelAndJoin(); }

void Pipeline::setScene(std::shared_ptr<const rad::Scene> scene) {
    PipelineSpec previous;
    if (driver_) previous = spec();
    cancelAndJoin();
    scene_ = std::move(scene);
    rad::RunContext context;
    context.cancel = cancel_;  // shares the flag: cancel_.cancel() stops the driver's stages
    context.progress = [this](const std::string& stage, double fraction) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.stage = stage;
        status_.stage_fraction = fraction;
    };
    context.warn = [this](const std::string& message) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (std::find(status_.warnings.begin(), status_.warnings.end(), message) == status_.warnings.end() &&
            status_.warnings.size() < 32)
            status_.warnings.push_back(message);
    };
    rad::DriverOptions options;
    options.snapshot_every = 1;  // every iteration can be scrubbed to (thinned past 512)
    driver_ = std::make_unique<rad::Driver>(scene_, options, context);
    if (!previous.mesher.empty()) {
        driver_->setMesher(rad::chooseKernel<rad::Mesher>(previous.mesher, "mesher"));
        driver_->setFormFactors(rad::chooseKernel<rad::FormFactorKernel>(previous.form_factors, "form factors"));
        driver_->setSolver(rad::chooseKernel<rad::Solver>(previous.solver, "solver"));
    }
    matrix_ = nullptr;
    need_begin_ = true;
    history_valid_ = false;
    std::lock_guard<std::mutex> lock(mutex_);
    mesh_.reset();
    status_.warnings = scene_->warnings;
    status_.error.clear();
    status_.elements = 0;
}

void Pipeline::stopRows() {
    if (rows_thread_.joinable()) {
        rows_stop_ = true;
        rows_thread_.join();
        // Stopped before it was complete: forget whose it was, so that the view asks again.
        if (rows_done_.load() < rows_total_.load()) rows_key_ = -1;
    }
    rows_stop_ = false;
    rows_running_ = false;
}

void Pipeline::computeRows(std::vector<std::size_t> rows, long key) {
    stopRows();
    rad::FormFactorMatrix* matrix = matrix_.load();
    long generation = 0;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        generation = status_.ff_generation;
    }
    rows_key_ = key;
    rows_generation_ = generation;
    rows_done_ = 0;
    rows_total_ = rows.size();
    if (!matrix || rows.empty()) return;
    rows_running_ = true;
    rows_thread_ = std::thread([this, matrix, rows = std::move(rows)] {
        lowerThisThreadsPriority();  // like the worker: the window first
        // Every row is one kernel call; stop between rows when asked. A failure (a cancel
        // of the driver's stages, a numerical error) ends the request quietly: the worker
        // reports errors of the matrix itself when the solver reaches that row.
        // A row is read under a lease: the worker cannot replace the matrix meanwhile, and
        // once it has (a refinement) the request is of a matrix that is gone: it ends.
        try {
            for (std::size_t i : rows) {
                if (rows_stop_) break;
                FormFactorLease lease = formFactors();
                if (lease.get() != matrix) break;
                matrix->row(i);
                ++rows_done_;
            }
        } catch (const std::exception&) {
        }
        rows_running_ = false;
    });
}

std::shared_ptr<const rad::Mesh> Pipeline::mesh() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return mesh_;
}

FormFactorLease Pipeline::formFactors(std::chrono::milliseconds wait) const {
    FormFactorLease lease;
    ++readers_waiting_;
    if (wait == std::chrono::milliseconds::max()) {
        lease.lock_ = std::shared_lock<std::shared_timed_mutex>(matrix_mutex_);
    } else {
        lease.lock_ = std::shared_lock<std::shared_timed_mutex>(matrix_mutex_, wait);
        if (!lease.lock_.owns_lock()) {
            --readers_waiting_;
            lease.busy_ = true;
            return lease;
        }
    }
    --readers_waiting_;
    lease.matrix_ = matrix_.load();
    if (lease.matrix_) lease.mesh_ = mesh();
    return lease;
}

std::optional<std::vector<rad::Interaction>> Pipeline::interactions(std::size_t element, const rad::Mesh* mesh,
                                                                     std::chrono::milliseconds wait) const {
    // The lock of a lease: while it is held shared, stepLocked() cannot run advance().
    ++readers_waiting_;
    std::shared_lock<std::shared_timed_mutex> lock(matrix_mutex_, wait);
    --readers_waiting_;
    if (!lock.owns_lock()) return std::nullopt;
    // Outside the solve loop a running worker may be replacing the solver (beginSolve): not then.
    // A new run only starts from this (the UI) thread, so an idle worker stays idle meanwhile.
    if (running_.load()) {
        std::lock_guard<std::mutex> guard(mutex_);
        if (status_.stage != "solve") return std::nullopt;
    }
    if (!history_valid_) return std::nullopt;
    const std::shared_ptr<const rad::Snapshot> latest = driver_->latest();
    if (!latest || !mesh || latest->mesh.get() != mesh || element >= mesh->size()) return std::nullopt;
    return driver_->interactions(element);
}

void Pipeline::stepLocked() {
    // Readers first: a frame's few rows wait at most one step, the step at most their rows.
    while (readers_waiting_.load() > 0) std::this_thread::yield();
    std::unique_lock<std::shared_timed_mutex> lock(matrix_mutex_);
    const std::size_t refinements = driver_->refinements().size();
    driver_->advance(1);
    if (driver_->refinements().size() != refinements) publishMesh();
}

void Pipeline::publishMesh() {
    // The driver moved the solve to a finer mesh (and a new matrix); the old ones live on in
    // the snapshots that hold them (the mesh) or are gone (the matrix: no lease can hold it now).
    std::shared_ptr<const rad::Mesh> mesh = driver_->sharedMesh();
    matrix_ = driver_->builtFormFactors();
    std::lock_guard<std::mutex> lock(mutex_);
    if (mesh == mesh_) return;
    mesh_ = std::move(mesh);
    status_.elements = mesh_->size();
    status_.refinements = driver_->refinements().size() - std::min(refinements_before_, driver_->refinements().size());
    status_.times = driver_->times();
    ++status_.mesh_generation;
    ++status_.ff_generation;
}

Pipeline::RowsProgress Pipeline::rowsProgress() const {
    return {rows_key_.load(), rows_done_.load(), rows_total_.load(), rows_running_.load(), rows_generation_.load()};
}

void Pipeline::cancelAndJoin() {
    stopRows();  // the matrix it reads may be about to go
    if (worker_.joinable()) {
        cancel_.cancel();
        worker_.join();
    }
    cancel_.reset();
    pause_requested_ = false;
}

void Pipeline::wait() {
    if (worker_.joinable()) worker_.join();
}

bool Pipeline::cancelForReload() {
    const bool resume = running_.load() || (!need_begin_ && history_valid_);
    cancelAndJoin();
    return resume;
}

void Pipeline::kernelsReloaded(bool mesher, bool form_factors, bool solver, bool run) {
    const PipelineSpec now = spec();
    // The specs are checked again: the new version may have other parameters (UserError then).
    if (mesher) setMesher(now.mesher);
    if (form_factors) setFormFactors(now.form_factors);
    if (solver) setSolver(now.solver);
    if (run) this->run();
}

template <class F>
void Pipeline::reconfigure(F&& change) {
    const bool was_running = running_.load();
    cancelAndJoin();
    change();
    need_begin_ = true;
    history_valid_ = false;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        edit_timing_.any = false;  // an edit of the solve that is gone
        status_.finished = false;
        status_.stopped_at = false;
        status_.error.clear();
    }
    if (was_running) start(-1, false);
}

void Pipeline::setMesher(const std::string& spec) {
    auto choice = rad::chooseKernel<rad::Mesher>(spec, "mesher");
    reconfigure([&] {
        clearStageWarnings();
        {
            std::lock_guard<std::mutex> lock(mutex_);
            mesh_.reset();
        }
        matrix_ = nullptr;
        driver_->setMesher(choice);
    });
}

void Pipeline::setFormFactors(const std::string& spec) {
    auto choice = rad::chooseKernel<rad::FormFactorKernel>(spec, "form factors");
    reconfigure([&] {
        clearStageWarnings();
        matrix_ = nullptr;
        driver_->setFormFactors(choice);
    });
}

void Pipeline::clearStageWarnings() {
    // The scene's own warnings stay; those of the stages being replaced go.
    std::lock_guard<std::mutex> lock(mutex_);
    status_.warnings = scene_->warnings;
}

void Pipeline::setSolver(const std::string& spec) {
    auto choice = rad::chooseKernel<rad::Solver>(spec, "solver");
    reconfigure([&] { driver_->setSolver(choice); });  // mesh and form factors are kept
}

void Pipeline::reset() {
    reconfigure([] {});
    std::lock_guard<std::mutex> lock(mutex_);
    status_.iteration = 0;
}

template <class F>
void Pipeline::applyEdit(F&& edit) {
    const bool was_running = running_.load();
    // Stop between two steps: unlike a kernel change, the solve is kept (a long stage, the rows
    // of a beginning solve, is cancelled as pause() does; the edit then finds no solve to go on from).
    pause();
    wait();
    stopRows();  // the matrix it reads may be about to go (a move)
    cancel_.reset();
    pause_requested_ = false;
    const bool had_solve = !need_begin_ && history_valid_;
    rad::EditContinuation how = rad::EditContinuation::NotBegun;
    try {
        how = edit(*driver_);
    } catch (...) {
        if (was_running) start(-1, false);
        throw;
    }
    // The mesh (a copy, or moved) and, after a move, the matrix are new; the old ones live on
    // in the snapshots that hold them (the mesh) or are gone (no lease can hold the matrix now).
    std::shared_ptr<const rad::Mesh> mesh = driver_->sharedMesh();
    rad::FormFactorMatrix* matrix = driver_->builtFormFactors();
    const bool new_matrix = matrix != matrix_.load();
    matrix_ = matrix;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        mesh_ = std::move(mesh);
        status_.elements = mesh_->size();
        ++status_.mesh_generation;
        if (new_matrix) ++status_.ff_generation;
        edit_timing_.any = how != rad::EditContinuation::NotBegun;
        edit_timing_.done = false;
        edit_timing_.what = driver_->edits().empty() ? "" : driver_->edits().back().what;
        edit_timing_.how = how;
        edit_timing_.iterations = 0;
        edit_timing_.seconds = driver_->edits().empty() ? 0.0 : driver_->edits().back().seconds;
        status_.finished = false;
    }
    edit_start_ = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(edit_timing_.seconds));
    edit_iteration_ = driver_->edits().empty() ? 0 : driver_->edits().back().iteration;
    // A restarted solve is a new run for the views (and the driver began it already: again is harmless).
    if (how == rad::EditContinuation::Restarted) need_begin_ = true;
    const bool going_on = how != rad::EditContinuation::NotBegun && !driver_->finished();
    if (how != rad::EditContinuation::NotBegun && driver_->finished()) {
        std::lock_guard<std::mutex> lock(mutex_);
        edit_timing_.done = true;  // within the tolerance at once (a finished solve would begin anew if run)
        status_.finished = true;
    }
    if (going_on ? (was_running || had_solve) : (was_running && how == rad::EditContinuation::NotBegun)) start(-1, false);
}

void Pipeline::editSurface(int surface, std::optional<rad::Rgb> emission, std::optional<rad::Rgb> reflectance) {
    applyEdit([&](rad::Driver& driver) { return driver.editSurface(surface, emission, reflectance); });
}

void Pipeline::moveSurface(int surface, const rad::Vec3& offset) {
    applyEdit([&](rad::Driver& driver) { return driver.moveSurface(surface, offset); });
}

void Pipeline::updateEditTiming() {
    // Under mutex_, on the worker.
    if (driver_->finished() && driver_->edits().empty() && driver_->summary().converged) {
        edit_timing_.cold_seconds = driver_->times().solve_s;  // from B = E, rows of F excluded
        edit_timing_.cold_iterations = driver_->summary().iterations;
    }
    if (!edit_timing_.any || edit_timing_.done) return;
    edit_timing_.iterations = driver_->summary().iterations - edit_iteration_;
    edit_timing_.seconds = std::chrono::duration<double>(Clock::now() - edit_start_).count();
    edit_timing_.done = driver_->finished();
}

Pipeline::EditTiming Pipeline::lastEdit() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return edit_timing_;
}

void Pipeline::run() {
    if (running_) return;
    start(-1, false);
}

void Pipeline::step(long steps) {
    if (running_ || steps <= 0) return;
    start(steps, false);
}

void Pipeline::computeAllFormFactors() {
    if (running_) return;
    start(0, true);
}

void Pipeline::pause() {
    pause_requested_ = true;
    // A long stage (form factors) only notices a cancel: pausing there cancels it, and the
    // driver keeps whatever rows were complete.
    std::lock_guard<std::mutex> lock(mutex_);
    if (status_.stage != "solve") cancel_.cancel();
}

void Pipeline::setStopAt(std::vector<long> iterations) {
    std::sort(iterations.begin(), iterations.end());
    stop_at_ = std::move(iterations);
}

void Pipeline::start(long steps, bool complete_matrix) {
    if (worker_.joinable()) worker_.join();
    cancel_.reset();
    pause_requested_ = false;
    running_ = true;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.running = true;
        status_.error.clear();
        status_.stopped_at = false;
    }
    worker_ = std::thread([this, steps, complete_matrix] { work(steps, complete_matrix); });
}

void Pipeline::publishRecords() {
    const auto& records = driver_->convergence();
    std::lock_guard<std::mutex> lock(mutex_);
    if (!runs_.empty()) {
        auto& target = runs_.back().records;
        for (std::size_t k = records_published_; k < records.size(); ++k) target.push_back(records[k]);
        records_published_ = records.size();
        const auto& all = driver_->refinements();
        runs_.back().refinements.assign(all.begin() + long(std::min(refinements_before_, all.size())), all.end());
        status_.refinements = runs_.back().refinements.size();
    }
    status_.times = driver_->times();
    status_.summary = driver_->summary();
    status_.solver_statistics = driver_->solverStatistics();
    status_.iteration = status_.summary.iterations;
    status_.residual = status_.summary.residual;
    if (!records.empty()) status_.unshot_power = records.back().unshot_power;
    status_.finished = driver_->finished() && history_valid_;
    updateEditTiming();
    ++runs_version_;
}

void Pipeline::work(long steps, bool complete_matrix) {
    lowerThisThreadsPriority();
    auto setStage = [this](const char* stage) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.stage = stage;
        status_.stage_fraction = 0;
    };
    try {
        setStage("mesh");
        std::shared_ptr<const rad::Mesh> built = driver_->sharedMesh();
        const rad::Mesh& mesh = *built;
        if (built != this->mesh()) {
            // The mesh is shown at once; the scene analysis (its occlusion answer) comes after,
            // and the solve starts when it ends.
            {
                std::lock_guard<std::mutex> lock(mutex_);
                mesh_ = built;
                status_.effects.clear();
                status_.elements = mesh.size();
                status_.times = driver_->times();
                ++status_.mesh_generation;
            }
            setStage("occlusion");
            const rad::Effects& effects = driver_->effects();
            std::lock_guard<std::mutex> lock(mutex_);
            status_.effects = {{"visibility", effects.visibility}, {"color", effects.color},
                               {"interreflection", effects.interreflection}, {"emitters", effects.emitters}};
        }
        // A method that stores no F (its traits say FormFactorAccess::None: hierarchical, a toy
        // that makes its rows per sweep) gets none: the matrix is made only when asked for.
        if (complete_matrix || driver_->solver().entry->traits.form_factors != rad::FormFactorAccess::None) {
            setStage("form factors");
            rad::FormFactorMatrix& matrix = driver_->formFactors();
            if (!matrix_) {
                matrix_ = &matrix;
                std::lock_guard<std::mutex> lock(mutex_);
                status_.times = driver_->times();
                ++status_.ff_generation;
            }
            if (complete_matrix) matrix.computeAll();
        }
        if (steps != 0) {
            if (need_begin_ || driver_->finished()) {
                ++solve_sequence_;  // odd: the history is about to be the new solve's
                try {
                    driver_->beginSolve();
                } catch (...) {
                    --solve_sequence_;  // no new solve after all (cancelled while computing rows)
                    throw;
                }
                need_begin_ = false;
                history_valid_ = true;
                RunRecord run;
                run.label = label_ + ": " + driver_->solver().shortSpec();  // short: it is the legend
                run.shooting = driver_->solver().entry->traits.shoots;
                std::lock_guard<std::mutex> lock(mutex_);
                runs_.push_back(std::move(run));
                records_published_ = 0;
                refinements_before_ = driver_->refinements().size();
                ++status_.solves;
                ++solve_sequence_;  // even: runs_.back() is the solve the history holds
            }
            setStage("solve");
            publishRecords();
            const long last_stop = stop_at_.empty() ? -1 : stop_at_.back();
            const bool obey_stop = steps < 0 && last_stop > 0 && driver_->summary().iterations < last_stop;
            const auto start = Clock::now();
            auto last_publish = start;
            auto rate_window = start;
            long window_iterations = 0, done = 0;
            bool stopped_at = false;
            while (!driver_->finished() && !pause_requested_) {
                if (steps > 0 && done >= steps) break;
                if (obey_stop && driver_->summary().iterations >= last_stop) {
                    stopped_at = true;
                    break;
                }
                stepLocked();
                ++done;
                ++window_iterations;
                const auto now = Clock::now();
                if (now - last_publish > std::chrono::milliseconds(5)) {
                    publishRecords();
                    last_publish = now;
                }
                if (now - rate_window > std::chrono::seconds(1)) {
                    std::lock_guard<std::mutex> lock(mutex_);
                    status_.iterations_per_second =
                        window_iterations / std::chrono::duration<double>(now - rate_window).count();
                    rate_window = now;
                    window_iterations = 0;
                }
                const double rate = rate_.load();
                if (rate > 0)
                    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                              std::chrono::duration<double>(done / rate)));
            }
            publishRecords();
            std::lock_guard<std::mutex> lock(mutex_);
            status_.stopped_at = stopped_at;
        }
        std::lock_guard<std::mutex> lock(mutex_);
        status_.stage.clear();
    } catch (const rad::Cancelled&) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.stage.clear();
    } catch (const rad::UserError& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.error = e.what();
    } catch (const rad::NumericalError& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.error = std::string("numerical failure: ") + e.what();
    } catch (const std::bad_alloc&) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.error = "out of memory (try a coarser mesh)";
    } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        status_.error = std::string("internal error: ") + e.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    status_.running = false;
    running_ = false;
}

PipelineStatus Pipeline::status() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return status_;
}

PipelineSpec Pipeline::spec() const {
    // The driver's choices are only replaced on the UI thread (after the worker is joined).
    return {driver_->mesher().spec(), driver_->formFactorKernel().spec(), driver_->solver().spec()};
}

std::shared_ptr<const rad::Snapshot> Pipeline::latest() const {
    if (!history_valid_) return nullptr;
    return driver_->latest();
}

std::vector<std::shared_ptr<const rad::Snapshot>> Pipeline::history() const {
    if (!history_valid_) return {};
    return driver_->history();
}

std::vector<std::shared_ptr<const rad::Snapshot>> Pipeline::history(long* solve) const {
    const long before = solve_sequence_.load();
    auto out = history();
    const long after = solve_sequence_.load();
    *solve = before == after && before % 2 == 0 ? before / 2 - 1 : -1;
    return out;
}

std::vector<RunRecord> Pipeline::runs() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return runs_;
}

}  // namespace sandbox
