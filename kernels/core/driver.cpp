#include "core/driver.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "core/occlusion.h"
#include "core/services.h"

namespace rad {

namespace {

// NAME:key=value,... of a chosen kernel: every parameter, or only those not at their default.
template <class Interface>
std::string specText(const StageChoice<Interface>& choice, bool only_changed) {
    if (!choice.entry) return "";
    std::string out = choice.entry->name;
    bool first = true;
    for (const ParamSpec& s : choice.entry->params) {
        if (only_changed && choice.params.value(s.name) == s.default_value) continue;
        out += (first ? ":" : ",") + s.name + "=" + toString(choice.params.value(s.name));
        first = false;
    }
    return out;
}

// A snapshot's own vectors (its mesh is shared and counted apart).
double snapshotVectorBytes(const Snapshot& s) {
    return double(sizeof(Snapshot)) + double(sizeof(Rgb)) * double(s.radiosity.capacity() + s.unshot.capacity() +
                                                                  s.residual_per_element.capacity() +
                                                                  s.standard_error.capacity() +
                                                                  s.display_radiosity.capacity());
}

}  // namespace

template <class Interface>
std::string StageChoice<Interface>::spec() const {
    return specText(*this, false);
}

template <class Interface>
std::string StageChoice<Interface>::shortSpec() const {
    return specText(*this, true);
}

template <class Interface>
StageChoice<Interface> chooseKernel(const std::string& text, const std::string& context) {
    KernelChoice choice;
    try {
        choice = parseKernelChoice(text);
    } catch (const UserError& e) {
        throw UserError(context + ": " + e.what());
    }
    StageChoice<Interface> out;
    out.entry = &registry<Interface>().get(choice.name, context);
    out.params = resolveParams(out.entry->params, choice, context);
    return out;
}

template struct StageChoice<Mesher>;
template struct StageChoice<FormFactorKernel>;
template struct StageChoice<Solver>;
template StageChoice<Mesher> chooseKernel<Mesher>(const std::string&, const std::string&);
template StageChoice<FormFactorKernel> chooseKernel<FormFactorKernel>(const std::string&, const std::string&);
template StageChoice<Solver> chooseKernel<Solver>(const std::string&, const std::string&);

double physicalMemoryBytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && size > 0 ? double(pages) * double(size) : 8e9;
}

double peakMemoryBytes() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.rfind("VmHWM:", 0) == 0) {
            std::istringstream in(line.substr(6));
            double kb = 0;
            in >> kb;
            return kb * 1024.0;
        }
    }
    return 0.0;
}

Driver::Driver(std::shared_ptr<const Scene> scene, DriverOptions options, RunContext context)
    : scene_(std::move(scene)), options_(options), context_(std::move(context)) {
    context_.seed = options_.seed;
    context_.threads = options_.threads;
    arena_ = options_.threads > 0 ? std::make_unique<tbb::task_arena>(options_.threads)
                                  : std::make_unique<tbb::task_arena>();
    mesher_ = chooseKernel<Mesher>(DefaultKernels::mesher, "default mesher");
    form_factors_ = chooseKernel<FormFactorKernel>(DefaultKernels::form_factors, "default form factors");
    solver_ = chooseKernel<Solver>(DefaultKernels::solver, "default solver");
}

double Driver::memoryBudget() const {
    return options_.memory_budget_bytes > 0 ? options_.memory_budget_bytes : 0.5 * physicalMemoryBytes();
}

void Driver::setMesher(StageChoice<Mesher> choice) {
    mesher_ = std::move(choice);
    ff_matrix_.reset();
    ff_kernel_.reset();
    effects_.reset();
    services_.reset();
    mesh_.reset();
    finished_ = true;
}

void Driver::setFormFactors(StageChoice<FormFactorKernel> choice) {
    form_factors_ = std::move(choice);
    ff_matrix_.reset();
    ff_kernel_.reset();
    finished_ = true;
}

void Driver::setSolver(StageChoice<Solver> choice) {
    solver_ = std::move(choice);
    finished_ = true;
}

const Mesh& Driver::mesh() {
    if (!mesh_) {
        const auto start = std::chrono::steady_clock::now();
        mesher_instance_ = mesher_.entry->create(mesher_.params);
        refinements_.clear();
        context_.report("mesh", 0.0);
        Mesh built = arena_->execute([&] { return mesher_instance_->build(*scene_, context_); });
        if (built.elements.empty()) throw UserError(scene_->path + ": the mesh has no elements");
        mesh_ = std::make_shared<const Mesh>(std::move(built));
        services_ = std::make_unique<SceneServices>(*mesh_);
        context_.report("mesh", 1.0);
        times_.mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        times_.analysis_s = 0.0;  // the analyses of this mesh and of its refinements to come
    }
    return *mesh_;
}

const SceneOcclusion& Driver::sceneOcclusion() {
    mesh();
    return *arena_->execute([&] { return &services_->sceneOcclusion(&context_); });
}

const OcclusionAnalysis& Driver::occlusion() {
    mesh();
    return services_->occlusion();
}

SceneServices& Driver::services() {
    mesh();
    return *services_;
}

const Effects& Driver::effects() {
    if (!effects_) {
        const Mesh& m = mesh();
        const auto start = std::chrono::steady_clock::now();
        effects_ = analyseEffects(m, sceneOcclusion(), context_.full_computation);
        times_.analysis_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return *effects_;
}

double Driver::formFactorBytes(std::size_t n) const {
    if (!solver_.entry) return FormFactorMatrix::denseBytes(n);
    const SolverTraits& traits = solver_.entry->traits;
    switch (traits.form_factors) {
    case FormFactorAccess::None: return 0.0;  // the method stores what it declares itself
    case FormFactorAccess::RowsOnDemand: {
        // A shooter stores the rows it shoots: at most one per iteration (and every row).
        const double rows = std::min(double(n), double(solverLimits(*solver_.entry, solver_.params).max_iterations));
        return rows * double(n) * sizeof(double);
    }
    case FormFactorAccess::AllRows: break;
    }
    // A dense F of doubles, and for a direct solver one more matrix per LU in flight.
    return (traits.direct ? 3.0 : 1.0) * FormFactorMatrix::denseBytes(n);
}

void Driver::checkMemory(std::size_t n) const {
    const double bytes = formFactorBytes(n);
    const double factor = std::max(bytes / std::max(FormFactorMatrix::denseBytes(n), 1.0), 1e-30);
    if (bytes > memoryBudget()) {
        std::ostringstream msg;
        msg.precision(3);
        msg << scene_->path << ": " << n << " elements need " << bytes / 1e9
            << " GB for the form factors solver '" << solver_.entry->name << "' stores, over the memory budget of " << memoryBudget() / 1e9 << " GB; ";
        // Elements go as 1 / max_edge^2 and F as their square: the elements whose F fits.
        const double fits = std::sqrt(memoryBudget() / (8.0 * factor));
        msg << coarserMeshAdvice(double(n), 0.9 * fits) << ", or raise --memory-budget";
        throw UserError(msg.str());
    }
}

std::string Driver::coarserMeshAdvice(double n, double fits) const {
    std::ostringstream advice;
    advice.precision(3);
    const auto& values = mesher_.params.values();
    const double max_edge = values.count("max_edge") ? mesher_.params.real("max_edge") : -1.0;
    if (max_edge > 0.0) {
        // Elements go as 1 / max_edge^2: the max_edge that gives `fits`.
        advice << "use " << mesher_.entry->name << ":max_edge=" << max_edge * std::sqrt(n / fits) << " or more";
    } else if (max_edge == 0.0 && values.count("elements")) {
        // max_edge = 0 takes its edge from the elements target: a smaller target is the coarser mesh,
        // down to one element per input polygon.
        const double polygons = double(scene_->polygons.size());
        if (fits >= polygons) {
            advice << "use " << mesher_.entry->name << ":elements=" << std::to_string(long(std::floor(fits)))
                   << " or fewer (max_edge=0 takes its edge from that target)";
        } else {
            advice << "the scene's " << scene_->polygons.size() << " input polygons alone make more elements than fit";
            if (solver_.entry && solver_.entry->traits.form_factors != FormFactorAccess::None) {
                std::string none;
                for (const auto& [name, entry] : registry<Solver>().entries())
                    if (entry.traits.form_factors == FormFactorAccess::None) none += (none.empty() ? "" : ", ") + name;
                if (!none.empty()) advice << "; use a solver that stores no form factors (" << none << ")";
            }
        }
    } else {
        advice << "use a coarser mesh (a larger uniform max_edge)";
    }
    return advice.str();
}

void Driver::checkPredictedSize(bool with_form_factors) const {
    const double n = mesher_.entry->create(mesher_.params)->predictElements(*scene_);
    if (n < 0) return;
    if (with_form_factors) checkMemory(std::size_t(std::min(n, 1e15)));  // the dense F first: the larger need
    const double mesh_bytes = n * kMeshBytesPerElement;
    const double budget = memoryBudget();
    if (mesh_bytes <= budget) return;
    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const InputPolygon& p : scene_->polygons)
        for (const Vec3& v : p.vertices) lo = glm::min(lo, v), hi = glm::max(hi, v);
    std::ostringstream msg;
    msg.precision(3);
    msg << scene_->path << ": the scene is " << glm::length(hi - lo) << " " << (scene_->units.empty() ? "units" : scene_->units)
        << " across; " << mesher_.spec()
        << " would make about " << n << " elements, needing " << mesh_bytes / 1e9
        << " GB for the mesh, over the memory budget of " << budget / 1e9 << " GB";
    msg << "; " << coarserMeshAdvice(n, 0.8 * budget / kMeshBytesPerElement) << " (or raise --memory-budget)";
    throw UserError(msg.str());
}

FormFactorMatrix& Driver::formFactors() {
    const Mesh& m = mesh();
    if (!ff_matrix_) {
        checkMemory(m.size());
        ff_kernel_ = std::shared_ptr<FormFactorKernel>(form_factors_.entry->create(form_factors_.params));
        const auto start = std::chrono::steady_clock::now();
        RunContext prepare_context = context_;
        // The pair table only for a kernel that reads it (its rows are made as they are read).
        if (form_factors_.entry->traits.occlusion == OcclusionUse::Pairs) prepare_context.occlusion = &occlusion();
        prepare_context.services = services_.get();
        arena_->execute([&] { ff_kernel_->prepare(m, prepare_context); });
        ff_matrix_ = std::make_unique<FormFactorMatrix>(ff_kernel_, m, context_);
        times_.form_factors_s = (refining_ ? times_.form_factors_s : 0.0) +
                                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        all_rows_ = false;
        // The scene-level answer (OcclusionUse::SceneLevel): does anything block at all?
        if (!ff_kernel_->accountsForOcclusion() && sceneOcclusion().possibly_blocked)
            context_.warning("form factors '" + form_factors_.entry->name +
                             "' ignore occlusion, and a third surface may come between facing elements in this "
                             "scene; use a kernel that traces visibility (montecarlo or hemicube) for correct shadows");
    }
    return *ff_matrix_;
}

SolveSummary Driver::solve() {
    beginSolve();
    while (advance(1 << 30)) {
    }
    return summary_;
}

void Driver::buildSystem(bool trivial) {
    const Mesh& m = mesh();
    const SolverTraits& traits = solver_.entry->traits;
    // The form-factor matrix only for the methods that declare they use one.
    FormFactorMatrix* f = traits.form_factors == FormFactorAccess::None ? nullptr : &formFactors();
    if (!f && !refining_) times_.form_factors_s = 0.0;  // this solve computes none (a matrix kept from before is not its cost)
    if (f && traits.form_factors == FormFactorAccess::AllRows && !all_rows_ && !trivial) {
        const double before = f->secondsComputing();
        // A row with rho_i = 0 is never gathered (B_i = E_i), so it is not computed.
        const bool every_row = context_.full_computation;
        arena_->execute([&] {
            f->computeAll([&](std::size_t i) { return every_row || m.elements[i].reflectance != Rgb(0.0); });
        });
        times_.form_factors_s += f->secondsComputing() - before;
        all_rows_ = true;
    }
    ff_seconds_before_solve_ = f ? f->secondsComputing() : 0.0;
    // The pair table only for a solver that reads it (OcclusionUse::Pairs).
    const OcclusionAnalysis* pairs = traits.occlusion == OcclusionUse::Pairs ? &occlusion() : nullptr;
    system_ = std::make_unique<RadiositySystem>(
        RadiositySystem{m, f, context_.full_computation, !effects().color.simulated, &context_, services_.get(), pairs});
}

bool Driver::refineMesh() {
    // A solver with elements of its own (state_.mesh) refines them itself.
    if (!mesher_instance_ || state_.mesh) return false;
    const auto start = std::chrono::steady_clock::now();
    std::optional<Mesh> finer =
        arena_->execute([&] { return mesher_instance_->refine(*mesh_, state_.radiosity, context_); });
    if (!finer) return false;
    if (finer->elements.empty()) throw UserError(scene_->path + ": the refined mesh has no elements");
    // Warm start: each element begins at the value of the element it was cut from.
    std::vector<Rgb> guess;
    guess.reserve(finer->size());
    for (const Element& e : finer->elements)
        guess.push_back(e.parent >= 0 && std::size_t(e.parent) < state_.radiosity.size() ? state_.radiosity[std::size_t(e.parent)]
                                                                                         : e.emission);
    checkMemory(finer->size());
    // Rows the old matrix computed on demand since the last account are form-factor time.
    if (system_ && system_->matrix) {
        const double ff_during = system_->matrix->secondsComputing() - ff_seconds_before_solve_;
        times_.form_factors_s += ff_during;
        not_solving_s_ += ff_during;
    }
    RefinementRecord refinement;
    refinement.iteration = iteration_;
    refinement.elements_before = mesh_->size();
    refinement.elements_after = finer->size();
    // The old mesh lives on in the snapshots that hold it.
    system_.reset();
    ff_matrix_.reset();
    ff_kernel_.reset();
    all_rows_ = false;
    effects_.reset();
    services_.reset();
    mesh_ = std::make_shared<const Mesh>(std::move(*finer));
    services_ = std::make_unique<SceneServices>(*mesh_);
    refinement.mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    times_.mesh_s += refinement.mesh_s;
    const double ff_before = times_.form_factors_s;
    refining_ = true;
    buildSystem(false);
    refining_ = false;
    refinement.form_factors_s = times_.form_factors_s - ff_before;
    not_solving_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    refinements_.push_back(refinement);
    state_ = SolverState{};
    if (solver_.entry->traits.warm_start) state_.radiosity = std::move(guess);  // init() starts from it
    arena_->execute([&] { solver_instance_->init(*system_, state_); });
    record(true);
    return true;
}

void Driver::beginSolve() {
    const Mesh& m = mesh();
    solver_instance_ = solver_.entry->create(solver_.params);
    const SolverTraits& traits = solver_.entry->traits;
    const bool direct = traits.direct;
    const SolverLimits limits = solverLimits(*solver_.entry, solver_.params);
    summary_ = {};
    summary_.tolerance = limits.tolerance;
    summary_.max_iterations = limits.max_iterations;
    // A mesh the method cannot hold is refused before the scene analysis (its occlusion pass).
    arena_->execute([&] { solver_instance_->checkFits(m, context_); });
    // Nothing emits, or nothing reflects: B = E is the solution, no form factor needed.
    const Effects& needed = effects();
    const bool trivial = !needed.emitters.simulated || !needed.interreflection.simulated;
    if (!needed.emitters.simulated) context_.warning("nothing emits light in this scene: the solution is B = 0");
    buildSystem(trivial);
    state_ = SolverState{};
    iteration_ = 0;
    convergence_.clear();
    edits_.clear();
    {
        std::lock_guard<std::mutex> lock(history_mutex_);
        history_.clear();
        history_bytes_ = 0.0;
        history_stride_ = std::max<long>(1, options_.snapshot_every);
    }
    solve_start_ = std::chrono::steady_clock::now();
    not_solving_s_ = 0.0;
    if (trivial) {
        // B = E exactly (E = 0 when nothing emits): r = E + rho F B - B = 0 with rho F B = 0.
        for (const Element& e : m.elements) state_.radiosity.push_back(e.emission);
        state_.residual_norm = 0.0;
        initial_residual_ = 0.0;
        record(true);
        finished_ = true;
        summary_.converged = true;
        return;
    }
    arena_->execute([&] { solver_instance_->init(*system_, state_); });
    initial_residual_ = state_.residual_norm;
    finished_ = false;
    const bool done = state_.residual_norm <= summary_.tolerance && !direct;
    record(true);
    if (done) {
        finished_ = true;
        summary_.converged = true;
    }
}

bool Driver::advance(long steps) {
    for (long s = 0; s < steps && !finished_; ++s) {
        context_.throwIfCancelled();
        arena_->execute([&] { solver_instance_->step(*system_, state_); });
        ++iteration_;
        for (const Rgb& b : state_.radiosity)
            if (!std::isfinite(b.r) || !std::isfinite(b.g) || !std::isfinite(b.b))
                throw NumericalError("solver '" + solver_.entry->name + "' produced a non-finite radiosity at iteration " +
                                     std::to_string(iteration_));
        if (!std::isfinite(state_.residual_norm))
            throw NumericalError("solver '" + solver_.entry->name + "': the residual is not finite at iteration " +
                                 std::to_string(iteration_));
        if (state_.residual_norm > 1e8 * std::max(initial_residual_, 1.0))
            throw NumericalError("solver '" + solver_.entry->name + "' diverged: residual " +
                                 std::to_string(state_.residual_norm) + " at iteration " + std::to_string(iteration_));
        const bool converged = solver_.entry->traits.direct || state_.residual_norm <= summary_.tolerance;
        const bool out_of_steps = iteration_ >= summary_.max_iterations;
        finished_ = converged || out_of_steps;
        if (finished_) summary_.converged = converged;
        record(finished_);
        // Converged on this mesh: a mesher that refines gives a finer one, and the solve goes on
        // there from the parents' values (the iteration count and the clock go on too).
        if (converged && refineMesh()) {
            finished_ = false;
            summary_.converged = false;
            continue;
        }
        if (iteration_ % 64 == 0 || finished_) {
            // Progress: how far the residual has come, on a log scale, toward the tolerance
            // (or the share of max_iterations used, whichever is further).
            double fraction = double(iteration_) / double(std::max<long>(summary_.max_iterations, 1));
            if (summary_.tolerance > 0 && initial_residual_ > summary_.tolerance && state_.residual_norm > 0)
                fraction = std::max(fraction, std::log(initial_residual_ / state_.residual_norm) /
                                                  std::log(initial_residual_ / summary_.tolerance));
            context_.report("solve", finished_ ? 1.0 : std::clamp(fraction, 0.0, 0.99));
        }
    }
    summary_.iterations = iteration_;
    summary_.residual = state_.residual_norm;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start_).count();
    const double ff_now = system_ && system_->matrix ? system_->matrix->secondsComputing() : 0.0;
    const double ff_during = ff_now - ff_seconds_before_solve_;
    times_.form_factors_s += ff_during;
    not_solving_s_ += ff_during;
    ff_seconds_before_solve_ = ff_now;
    times_.solve_s = elapsed - not_solving_s_;  // the clock ran on while rows and refined meshes were made
    return !finished_;
}

void Driver::record(bool force_snapshot) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start_).count();
    convergence_.push_back({iteration_, t, state_.residual_norm, state_.unshot_power});
    // Every K-th iteration, or (K = 0) iterations 0, 1, 2, 4, 8, ...
    const long k = options_.snapshot_every;
    const bool due = k > 0 ? iteration_ % k == 0 : (iteration_ & (iteration_ - 1)) == 0;
    if (!due && !force_snapshot) return;
    auto snapshot = std::make_shared<Snapshot>();
    snapshot->iteration = iteration_;
    snapshot->time_s = t;
    snapshot->residual = state_.residual_norm;
    snapshot->unshot_power = state_.unshot_power;
    snapshot->last_element = state_.last_element;
    snapshot->radiosity = state_.radiosity;
    snapshot->unshot = state_.unshot;
    snapshot->residual_per_element = state_.residual;
    snapshot->standard_error = state_.standard_error;
    snapshot->display_radiosity = state_.display_radiosity;
    snapshot->mesh = state_.mesh ? state_.mesh : mesh_;  // a solver's own elements, else the mesh
    std::shared_ptr<const Snapshot> frozen = std::move(snapshot);
    {
        std::lock_guard<std::mutex> lock(history_mutex_);
        latest_ = frozen;
        if (iteration_ % history_stride_ == 0 || force_snapshot || k == 0) {
            // A mesh never comes back once replaced: it is new to the history when the last one's differs.
            const bool new_mesh = history_.empty() || history_.back()->mesh != frozen->mesh;
            history_bytes_ += snapshotVectorBytes(*frozen) + (new_mesh && frozen->mesh ? meshBytes(*frozen->mesh) : 0.0);
            history_.push_back(frozen);
        }
        const double byte_bound = historyByteBound();
        while (history_.size() > 2 && (history_.size() > options_.history_capacity || history_bytes_ > byte_bound)) {
            // Thin out: keep every other snapshot (and the first and the last), double the stride.
            std::deque<std::shared_ptr<const Snapshot>> kept;
            for (std::size_t k = 0; k < history_.size(); ++k)
                if (k % 2 == 0 || k + 1 == history_.size()) kept.push_back(history_[k]);
            history_.swap(kept);
            history_stride_ *= 2;
            history_bytes_ = rad::historyBytes({history_.begin(), history_.end()});
        }
    }
    for (const Observer& observer : observers_) observer(frozen);
}

std::shared_ptr<const Snapshot> Driver::latest() const {
    std::lock_guard<std::mutex> lock(history_mutex_);
    return latest_;
}

std::vector<std::shared_ptr<const Snapshot>> Driver::history() const {
    std::lock_guard<std::mutex> lock(history_mutex_);
    return {history_.begin(), history_.end()};
}

double Driver::historyBytes() const {
    std::lock_guard<std::mutex> lock(history_mutex_);
    return history_bytes_;
}

double Driver::historyByteBound() const {
    return options_.history_bytes > 0 ? options_.history_bytes : 0.25 * memoryBudget();
}

double meshBytes(const Mesh& mesh) {
    double bytes = double(sizeof(Mesh)) + double(mesh.surfaces.capacity() * sizeof(Surface)) +
                   double(mesh.points.capacity() * sizeof(Vec3)) + double(mesh.anchors.capacity() * sizeof(Anchor)) +
                   double(mesh.boundaries.capacity() * sizeof(std::array<Vec3, 2>));
    bytes += double(mesh.elements.capacity() * sizeof(Element));
    for (const Element& e : mesh.elements) bytes += double(e.vertex_ids.capacity() * sizeof(int));
    bytes += double(mesh.polygons.capacity() * sizeof(InputPolygon));
    for (const InputPolygon& p : mesh.polygons)
        bytes += double(p.vertices.capacity() * sizeof(Vec3) + p.texcoords.capacity() * sizeof(glm::dvec2));
    return bytes;
}

double historyBytes(const std::vector<std::shared_ptr<const Snapshot>>& history) {
    double bytes = 0.0;
    std::vector<const Mesh*> meshes;
    for (const auto& snapshot : history) {
        bytes += snapshotVectorBytes(*snapshot);
        if (snapshot->mesh) meshes.push_back(snapshot->mesh.get());
    }
    std::sort(meshes.begin(), meshes.end());
    meshes.erase(std::unique(meshes.begin(), meshes.end()), meshes.end());
    for (const Mesh* mesh : meshes) bytes += meshBytes(*mesh);
    return bytes;
}

}  // namespace rad
