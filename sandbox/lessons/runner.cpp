#include "lessons/runner.h"

#include <algorithm>
#include <map>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>

#include "accuracy/error_measure.h"
#include "accuracy/reference.h"
#include "core/display.h"
#include "core/errors.h"
#include "figures/canvas.h"
#include "figures/chart.h"
#include "io/output.h"
#include "lessons/render.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace rad::lessons {

namespace {

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

const char* say(Language language, const char* en, const char* cs) { return language == Language::cs ? cs : en; }

// A source node of one of the picked element's links, for the links view.
struct LinkPatch {
    std::vector<Vec3> polygon;
    Vec3 normal{0.0}, centre{0.0};
    int level = 0;  // the link's: the finer of its two ends
};

// A colour per quadtree level (the palette without its black).
fig::Colour levelColour(int level) { return fig::paletteColour(std::size_t(level) % 6); }

}  // namespace

// One scene image, to be placed in the step's montage.
struct LessonRunner::Tile {
    std::string caption;
    fig::Image image;
};

// A run's convergence, for the convergence view.
struct LessonRunner::RunHistory {
    std::string caption;
    std::vector<ConvergenceRecord> records;
};

struct LessonRunner::State {
    std::unique_ptr<Driver> driver;
    std::string scene_path, effects = "auto";
    std::optional<std::string> mesher, form_factors, solver;  // as the steps set them
    bool begun = false;     // beginSolve() since the pipeline last changed
    long picked = -1;
    std::set<long> wanted;  // iterations whose snapshots a step shows
    std::map<long, std::shared_ptr<const Snapshot>> captured;
    std::map<std::string, std::shared_ptr<const Scene>> scenes;
    std::map<std::string, Reference> references;
    // The exact kernel's F for a mesh, by scene path and mesher spec (form_factor_error, missed_pairs).
    std::map<std::string, std::vector<std::vector<double>>> exact;
    std::map<std::string, std::vector<RunHistory>> histories;  // by step label
    std::optional<json> x;  // the current series value
    std::string display;    // the step's display kernel SPEC for error(probes) (empty: Gouraud)
    // Seconds spent on form-factor rows that the runner computed itself (for a measure, before
    // any solve asked for them): part of time(form_factors), which the driver does not see.
    double extra_form_factor_seconds = 0.0;
    // The last edit action: wall seconds from it through the actions after it (-1: none since the
    // pipeline changed or a reset).
    double since_edit_s = -1.0;
};

LessonRunner::LessonRunner(const Lesson& lesson, RunnerOptions options)
    : lesson_(lesson), options_(std::move(options)), state_(std::make_unique<State>()) {
    outcome_.steps.resize(lesson_.steps.size());
}

LessonRunner::~LessonRunner() = default;

Driver* LessonRunner::driver() { return state_->driver.get(); }

namespace {

const Scene& sceneOf(std::map<std::string, std::shared_ptr<const Scene>>& cache, const std::string& path) {
    auto& slot = cache[path];
    if (!slot) slot = std::make_shared<Scene>(loadScene(path));
    return *slot;
}

}  // namespace

const Outcome& LessonRunner::runAll() {
    const auto start = std::chrono::steady_clock::now();
    while (next_ < lesson_.steps.size()) runStep();
    checkClaim();
    outcome_.seconds = seconds(start);
    return outcome_;
}

bool LessonRunner::checkClaim() {
    auto name = [&](const std::string& n) -> Value {
        const auto it = outcome_.values.find(n);
        if (it == outcome_.values.end()) throw UserError(lesson_.claim.where + ": '" + n + "' has not been measured yet");
        return it->second;
    };
    auto call = [&](const Node& c) -> Value {
        throw UserError(lesson_.claim.where + ": '" + c.text + "()' is not a function of a claim");
    };
    const double value = lesson_.claim.check.number(name, call);
    outcome_.held = value != 0.0 && std::isfinite(value);
    outcome_.explanation = lesson_.claim.check.explain(name, call);
    return outcome_.held;
}

void LessonRunner::runStep() {
    if (next_ >= lesson_.steps.size()) return;
    throwIfCancelled();
    const std::size_t k = next_++;
    const Step& step = lesson_.steps[k];
    State& st = *state_;
    const Language lang = options_.language;
    const auto step_start = std::chrono::steady_clock::now();
    StepOutcome& result = outcome_.steps[k];
    const bool draw = !options_.figures.empty();
    const bool show_scene = std::find(step.show.views.begin(), step.show.views.end(), "scene") != step.show.views.end() ||
                            std::find(step.show.views.begin(), step.show.views.end(), "form_factors") != step.show.views.end();

    std::vector<json> runs = step.series.empty() ? std::vector<json>{json()} : step.series;
    std::map<std::string, std::vector<double>> series_values;  // this step's measures, run by run
    std::vector<std::vector<Tile>> tiles;
    std::vector<RunHistory> histories;

    for (std::size_t made = 0; made < runs.size() * std::size_t(step.repeats); ++made) {
        throwIfCancelled();
        // Run r, its repeat-th making; a repeat starts from a fresh pipeline (a new driver).
        const std::size_t r = made / std::size_t(step.repeats);
        const int repeat = int(made % std::size_t(step.repeats));
        const bool last_repeat = repeat + 1 == step.repeats;
        if (repeat > 0) st.driver.reset();
        const json& x = runs[r];
        st.x = x.is_null() ? std::nullopt : std::optional<json>(x);
        st.display = step.display;
        auto sub = [&](const std::string& text) { return x.is_null() ? text : substitute(text, x); };
        const std::string run_caption =
            x.is_null() ? step.label : (step.label.empty() ? "x" : step.label) + " = " + seriesText(x);
        if (options_.log) {
            std::string line = std::string(say(lang, "step ", "krok ")) + std::to_string(k + 1) + "/" +
                               std::to_string(lesson_.steps.size());
            if (!run_caption.empty()) line += " (" + run_caption + ")";
            if (runs.size() > 1) line += ", run " + std::to_string(r + 1) + "/" + std::to_string(runs.size());
            if (step.repeats > 1) line += ", repeat " + std::to_string(repeat + 1) + "/" + std::to_string(step.repeats);
            options_.log(line);
        }

        // 1. The pipeline change: a new driver for a new scene (or effects), else new kernels only
        //    where the SPEC differs, so that the mesh and the form factors stay cached.
        const PipelineChange& change = step.pipeline;
        std::string scene_path = st.scene_path;
        if (change.scene) {
            const fs::path written = sub(*change.scene);
            scene_path = (written.is_absolute() ? written : lesson_.folder / written).lexically_normal().string();
        }
        const std::string effects = change.effects ? sub(*change.effects) : st.effects;
        if (change.mesher) st.mesher = sub(*change.mesher);
        if (change.form_factors) st.form_factors = sub(*change.form_factors);
        if (change.solver) st.solver = sub(*change.solver);
        if (!scene_path.empty() && (!st.driver || scene_path != st.scene_path || effects != st.effects)) {
            st.scene_path = scene_path;
            st.effects = effects;
            const Scene& scene = sceneOf(st.scenes, scene_path);
            DriverOptions driver_options;
            driver_options.seed = lesson_.seed;
            driver_options.threads = lesson_.threads;
            driver_options.snapshot_every = 1;
            RunContext context;
            context.cancel = options_.cancel;
            context.full_computation = effects == "all";
            context.progress = options_.progress;
            context.warn = options_.warn;
            st.driver = std::make_unique<Driver>(st.scenes[scene_path], driver_options, context);
            st.driver->addObserver([&st](const std::shared_ptr<const Snapshot>& snapshot) {
                if (st.wanted.count(snapshot->iteration)) st.captured[snapshot->iteration] = snapshot;
            });
            (void)scene;
            st.begun = false;
            st.since_edit_s = -1.0;
            st.picked = -1;
            st.extra_form_factor_seconds = 0.0;
        }
        if (!st.driver) continue;  // narration only, before any scene
        Driver& driver = *st.driver;
        const Scene& scene = driver.scene();
        auto choose = [&](const std::optional<std::string>& given, const std::optional<std::string>& from_scene,
                          const char* fallback) { return given ? *given : from_scene ? *from_scene : std::string(fallback); };
        const auto mesher = chooseKernel<Mesher>(choose(st.mesher, scene.pipeline.mesher, DefaultKernels::mesher), step.where);
        const auto ff = chooseKernel<FormFactorKernel>(
            choose(st.form_factors, scene.pipeline.form_factors, DefaultKernels::form_factors), step.where);
        const auto solver = chooseKernel<Solver>(choose(st.solver, scene.pipeline.solver, DefaultKernels::solver), step.where);
        if (mesher.spec() != driver.mesher().spec())
            driver.setMesher(mesher), st.begun = false, st.picked = -1, st.extra_form_factor_seconds = 0.0;
        if (ff.spec() != driver.formFactorKernel().spec())
            driver.setFormFactors(ff), st.begun = false, st.extra_form_factor_seconds = 0.0;
        if (solver.spec() != driver.solver().spec()) driver.setSolver(solver), st.begun = false;

        // 2. The actions.
        st.wanted = std::set<long>(step.show.iterations.begin(), step.show.iterations.end());
        st.captured.clear();
        auto begin = [&] {
            if (!st.begun) driver.beginSolve();
            st.begun = true;
        };
        for (const Action& a : step.actions) {
            throwIfCancelled();
            const auto action_start = std::chrono::steady_clock::now();
            const bool after_edit = st.since_edit_s >= 0.0 && a.kind != Action::Kind::edit;
            if (a.kind == Action::Kind::reset) st.since_edit_s = -1.0;
            switch (a.kind) {
                case Action::Kind::run:
                    begin();
                    while (driver.advance(1L << 20)) {
                    }
                    break;
                case Action::Kind::run_until:
                    begin();
                    while (!driver.finished() && !(a.iteration >= 0 && driver.summary().iterations >= a.iteration) &&
                           !(a.residual > 0 && driver.latest()->residual <= a.residual))
                        driver.advance(1);
                    break;
                case Action::Kind::step:
                    begin();
                    driver.advance(a.count);
                    break;
                case Action::Kind::reset:
                    driver.beginSolve();
                    st.begun = true;
                    break;
                case Action::Kind::edit: {
                    begin();  // an edit of a solve: of B = E when none has run yet
                    const auto edit_start = std::chrono::steady_clock::now();
                    const int surface = driver.surfaceIndex(a.surface);
                    if (a.emission || a.reflectance) driver.editSurface(surface, a.emission, a.reflectance);
                    if (a.move) driver.moveSurface(surface, *a.move);
                    st.since_edit_s = seconds(edit_start);
                    if (options_.log)
                        options_.log("  edit " + driver.edits().back().what + " (" + continuationName(driver.edits().back().how) + ")");
                    break;
                }
                case Action::Kind::pick: {
                    // An element of the solution: a solver's own (hierarchical leaves) once it has begun.
                    const auto latest = st.begun ? driver.latest() : nullptr;
                    const std::size_t elements = latest && latest->mesh ? latest->mesh->size() : driver.mesh().size();
                    if (a.element >= long(elements))
                        throw UserError(a.where + ": element " + std::to_string(a.element) + " does not exist (the solution has " +
                                        std::to_string(elements) + " elements)");
                    st.picked = a.element;
                    break;
                }
            }
            if (after_edit && st.since_edit_s >= 0.0) st.since_edit_s += seconds(action_start);
        }
        // Iteration 0 is B = E: begun solves record it; the rest the observer caught.
        if (st.begun) {
            for (const auto& snapshot : driver.history())
                if (st.wanted.count(snapshot->iteration) && !st.captured.count(snapshot->iteration))
                    st.captured[snapshot->iteration] = snapshot;
        }

        // 3. The measures, in the file's order; a name measured earlier in this run is its number.
        std::map<std::string, double> this_run;
        auto lookup = [&](const std::string& name) -> Value {
            if (const auto it = this_run.find(name); it != this_run.end()) return Value::number(it->second);
            if (const auto it = outcome_.values.find(name); it != outcome_.values.end()) return it->second;
            throw UserError(step.where + ": '" + name + "' has not been measured");
        };
        for (const Measure& m : step.measure) {
            auto call = [&](const Node& c) -> Value { return Value::number(measureRun(c, m.where)); };
            const double value = m.expression.number(lookup, call);
            this_run[m.name] = value;
            std::vector<double>& values = series_values[m.name];
            if (repeat == 0) values.push_back(value);
            else values.back() = std::min(values.back(), value);  // the least over the repeats
        }

        // 4. What the step shows of this run (its last making).
        if (!last_repeat) continue;
        if (st.begun) histories.push_back({run_caption.empty() ? "run" : run_caption, driver.convergence()});
        if (draw && show_scene) tiles.push_back(sceneTiles(step, run_caption));
    }

    // The step's quantities: numbers, or series over its runs; then those derived from them.
    for (auto& [name, values] : series_values)
        outcome_.values[name] = step.series.empty() ? Value::number(values.front()) : Value::of(values);
    for (const Measure& m : step.derive) {
        auto lookup = [&](const std::string& name) -> Value {
            if (const auto it = outcome_.values.find(name); it != outcome_.values.end()) return it->second;
            throw UserError(m.where + ": '" + name + "' has not been measured");
        };
        auto call = [&](const Node& c) -> Value { throw UserError(m.where + ": '" + c.text + "()' is not a function here"); };
        outcome_.values[m.name] = Value::number(m.expression.number(lookup, call));
    }
    if (!step.label.empty()) st.histories[step.label] = histories;
    if (draw) drawFigures(k, tiles, histories, result);
    result.seconds = seconds(step_start);
}

}  // namespace rad::lessons

namespace rad::lessons {

double LessonRunner::measureRun(const Node& c, const std::string& where) {
    State& st = *state_;
    if (!st.driver) throw UserError(where + ": nothing to measure before a scene is set");
    Driver& driver = *st.driver;
    const std::string& f = c.text;
    const auto snapshot = st.begun ? driver.latest() : nullptr;
    // The solution's elements: the solve's own (a hierarchical solver's leaves) once it has
    // begun, else the mesh. The form-factor measures below use the mesh F was computed on.
    const Mesh& mesh = snapshot && snapshot->mesh ? *snapshot->mesh : driver.mesh();
    const std::size_t n = mesh.size();
    auto needSolve = [&] {
        if (!st.begun || !driver.latest())
            throw UserError(where + ": " + f + "() measures a solve: give the step an action (run, step, run_until)");
    };
    if (f == "elements") return double(n);
    if (f == "solver_statistic" || f == "links") {
        needSolve();
        const nlohmann::json stats = driver.solverStatistics();
        if (f == "links") {
            // links(LEVEL): the solver's links whose finer end is at LEVEL (0: the input mesh's elements).
            if (!stats.contains("links_per_level"))
                throw UserError(where + ": links() counts a hierarchical solver's links; " + driver.solver().entry->name +
                                " has none");
            const auto& per_level = stats.at("links_per_level");
            const std::size_t level = std::size_t(c.args[0]->number);
            return level < per_level.size() ? per_level[level].get<double>() : 0.0;
        }
        const std::string& name = c.args[0]->text;
        if (!stats.contains(name) || !stats.at(name).is_number()) {
            std::string list;
            for (const auto& [key, value] : stats.items())
                if (value.is_number()) list += (list.empty() ? "" : ", ") + key;
            throw UserError(where + ": " + driver.solver().entry->name + " has no statistic '" + name +
                            "'; its numbers: " + (list.empty() ? "none" : list));
        }
        return stats.at(name).get<double>();
    }
    if (f == "link_share") {
        // link_share(D_MIN, D_MAX, MAX_LEVEL): over every element's links (Driver::interactions:
        // its own and its ancestors'), those to a node whose centre lies D_MIN <= d < D_MAX from
        // the element's centre; the share of them whose finer end is at MAX_LEVEL or coarser.
        needSolve();
        const double d_min = c.args[0]->number, d_max = c.args[1]->number;
        const int max_level = int(c.args[2]->number);
        std::size_t in_shell = 0, coarse = 0;
        for (std::size_t e = 0; e < n; ++e)
            for (const Interaction& link : driver.interactions(e)) {
                Vec3 centre(0.0);
                for (const Vec3& v : link.source) centre += v;
                centre /= double(link.source.size());
                const double d = glm::length(centre - mesh.elements[e].centroid);
                if (d < d_min || d >= d_max) continue;
                ++in_shell;
                coarse += std::max(link.source_level, link.receiver_level) <= max_level;
            }
        if (in_shell == 0)
            throw UserError(where + ": link_share(): no link of " + driver.solver().entry->name + " spans " +
                            std::to_string(d_min) + " to " + std::to_string(d_max) + " (a hierarchical solver has links)");
        return double(coarse) / double(in_shell);
    }
    if (f == "x") {
        if (!st.x || !st.x->is_number()) throw UserError(where + ": x() needs a series of numbers");
        return st.x->get<double>();
    }
    if (f == "time") {
        const StageTimes& t = driver.times();
        const std::string& stage = c.args[0]->text;
        if (stage == "mesh") return t.mesh_s;
        if (stage == "form_factors") return t.form_factors_s + st.extra_form_factor_seconds;
        if (stage == "solve") return t.solve_s;
        return t.mesh_s + t.form_factors_s + st.extra_form_factor_seconds + t.solve_s;  // total
    }
    if (f == "iterations") return needSolve(), double(driver.summary().iterations);
    if (f == "edit_iterations" || f == "edit_time") {
        needSolve();
        if (st.since_edit_s < 0.0 || driver.edits().empty())
            throw UserError(where + ": " + f + "() measures the solve after an edit: give an earlier action {\"edit\": ...}");
        if (f == "edit_time") return st.since_edit_s;
        return double(driver.summary().iterations - driver.edits().back().iteration);
    }
    if (f == "converged") return needSolve(), driver.summary().converged ? 1.0 : 0.0;
    if (f == "residual") return needSolve(), driver.latest()->residual;
    if (f == "unshot" || f == "unshot_share") {
        needSolve();
        if (snapshot->unshot.empty())
            throw UserError(where + ": " + f + "() needs a shooting solver (southwell); " + driver.solver().entry->name +
                            " gathers");
        // The unshot power of element i: A_i sum_c dB_ic.
        std::vector<double> power(n);
        for (std::size_t i = 0; i < n; ++i) {
            const Rgb& d = snapshot->unshot[i];
            power[i] = mesh.elements[i].area * (d.r + d.g + d.b);
        }
        const double total = std::accumulate(power.begin(), power.end(), 0.0);
        if (f == "unshot") {
            double emitted = 0.0;  // sum_i A_i sum_c E_ic
            for (const Element& e : mesh.elements) emitted += e.area * (e.emission.r + e.emission.g + e.emission.b);
            return emitted > 0 ? total / emitted : 0.0;
        }
        const double fraction = c.args[0]->number;
        const std::size_t top = std::max<std::size_t>(1, std::size_t(std::ceil(fraction * double(n))));
        std::partial_sort(power.begin(), power.begin() + long(std::min(top, n)), power.end(), std::greater<double>());
        const double held = std::accumulate(power.begin(), power.begin() + long(std::min(top, n)), 0.0);
        return total > 0 ? held / total : 0.0;
    }
    if (f == "radiosity") {
        const std::string& surface = c.args[0]->text;
        int id = -1;
        for (std::size_t s = 0; s < mesh.surfaces.size(); ++s)
            if (mesh.surfaces[s].name == surface) id = int(s);
        if (id < 0) throw UserError(where + ": no surface '" + surface + "' in " + driver.scene().path);
        const int channel = c.args.size() == 2 ? (c.args[1]->text == "r" ? 0 : c.args[1]->text == "g" ? 1 : 2) : -1;
        double area = 0.0, sum = 0.0;  // B_S = sum_{i in S} A_i B_i / sum_{i in S} A_i
        for (std::size_t i = 0; i < n; ++i) {
            if (mesh.elements[i].surface != id) continue;
            const Rgb b = snapshot ? snapshot->radiosity[i] : mesh.elements[i].emission;
            area += mesh.elements[i].area;
            sum += mesh.elements[i].area * (channel < 0 ? (b.r + b.g + b.b) / 3.0 : b[channel]);
        }
        return area > 0 ? sum / area : 0.0;
    }
    if (f == "error" || f == "surface_error") {
        needSolve();
        const Scene& scene = driver.scene();
        auto it = st.references.find(scene.path);
        if (it == st.references.end()) {
            const fs::path file = defaultReferencePath(scene);
            Reference reference = readReference(file);
            if (reference.scene_hash != hashScene(scene))
                throw UserError(where + ": " + file.string() + " was computed for another version of " + scene.path +
                                "; recompute it with `radiosity reference`");
            it = st.references.emplace(scene.path, std::move(reference)).first;
        }
        const std::string& kind = c.args[0]->text;
        ErrorReport e;
        if (f == "surface_error") {
            e = measureError(mesh, snapshot->radiosity, it->second);
            for (const SurfaceError& s : e.surfaces)
                if (s.name == kind) return s.worst_channel;  // max_c |B_Sc - R_Sc| / R_Sc
            throw UserError(where + ": the reference of " + scene.path + " has no surface '" + kind + "'");
        }
        if (st.display.empty() || kind == "worst_face" || kind == "mean_face" || kind == "worst_surface" ||
            kind == "mean_surface" || kind == "probes_flat") {
            e = measureError(mesh, snapshot->radiosity, it->second);
        } else {
            // The probes as the step's display kernel reconstructs B(x) from this solution.
            const auto display = chooseDisplay(st.display, where).create();
            RunContext context;
            context.cancel = options_.cancel;
            context.seed = lesson_.seed;
            context.threads = lesson_.threads;
            display->prepare(mesh, snapshot->radiosity, context);
            e = measureError(mesh, snapshot->radiosity, it->second, *display);
        }
        if (kind == "worst_face") return e.worstError();
        if (kind == "mean_face") return e.facesMeasured() ? e.face_mean : e.surface_mean;
        if (kind == "worst_surface") return e.surface_max;
        if (kind == "mean_surface") return e.surface_mean;
        if (kind == "probes") return e.probe_smooth_l1;
        if (kind == "probes_flat") return e.probe_flat_l1;
        return e.probe_smooth_linf;  // probes_max
    }
    // The form-factor measures read every row of this run's F (computed now where missing, and
    // the time counted as form-factor time).
    if (&mesh != &driver.mesh())
        throw UserError(where + ": " + f + "() reads the form factors of the mesh, and " + driver.solver().entry->name +
                        " solves on elements of its own");
    FormFactorMatrix& matrix = driver.formFactors();
    if (matrix.rowsComputed() < n) {
        const double before = matrix.secondsComputing();
        matrix.computeAll();
        st.extra_form_factor_seconds += matrix.secondsComputing() - before;
    }
    if (f == "closure_error") {
        double worst = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            const auto row = matrix.row(i);
            worst = std::max(worst, std::abs(std::accumulate(row.begin(), row.begin() + long(n), 0.0) - 1.0));  // sum_j F_ij = 1
        }
        return worst;
    }
    if (f == "reciprocity_error") {
        double largest = 0.0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = 0; j < n; ++j) largest = std::max(largest, mesh.elements[i].area * matrix.at(i, j));
        double worst = 0.0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = i + 1; j < n; ++j) {
                const double a = mesh.elements[i].area * matrix.at(i, j), b = mesh.elements[j].area * matrix.at(j, i);
                const double scale = std::max(a, b);
                if (scale > 1e-9 * largest) worst = std::max(worst, std::abs(a - b) / scale);  // A_i F_ij = A_j F_ji
            }
        return worst;
    }
    // form_factor_error, missed_pairs: against the exact kernel on the same mesh.
    if (driver.sceneOcclusion().possibly_blocked)
        throw UserError(where + ": " + f + "() compares with the exact kernel, which ignores occlusion, and " +
                        driver.scene().path + " has pairs that may be blocked: use a scene nothing blocks");
    const std::string key = driver.scene().path + "|" + driver.mesher().spec();
    auto& exact = st.exact[key];
    if (exact.empty()) {
        DriverOptions options;
        options.threads = lesson_.threads;
        RunContext context;
        context.cancel = options_.cancel;
        Driver reference(st.scenes[driver.scene().path], options, context);
        reference.setMesher(driver.mesher());
        reference.setFormFactors(chooseKernel<FormFactorKernel>("exact", where));
        FormFactorMatrix& m = reference.formFactors();
        m.computeAll();
        exact.resize(n);
        for (std::size_t i = 0; i < n; ++i) exact[i].assign(m.row(i).begin(), m.row(i).begin() + long(n));
    }
    double squared_error = 0.0, squared = 0.0;
    std::size_t pairs = 0, missed = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const auto row = matrix.row(i);
        for (std::size_t j = 0; j < n; ++j) {
            const double d = row[j] - exact[i][j];
            squared_error += d * d;  // sum (F - F_exact)^2
            squared += exact[i][j] * exact[i][j];
            if (exact[i][j] > 0.0) {
                ++pairs;
                missed += row[j] == 0.0;
            }
        }
    }
    if (f == "missed_pairs") return pairs ? double(missed) / double(pairs) : 0.0;
    return squared > 0 ? std::sqrt(squared_error / squared) : 0.0;
}

std::vector<LessonRunner::Tile> LessonRunner::sceneTiles(const Step& step, const std::string& run_caption) {
    State& st = *state_;
    std::vector<Tile> tiles;
    if (!st.driver) return tiles;
    Driver& driver = *st.driver;
    const Mesh& current_mesh = driver.mesh();
    const Show& show = step.show;
    const Language lang = options_.language;
    RenderSettings settings;
    settings.width = show.width;
    settings.height = show.height;
    settings.camera = show.camera ? *show.camera : driver.scene().camera ? *driver.scene().camera : defaultCamera(current_mesh);
    const double exposure = show.exposure > 0 ? show.exposure : automaticExposure(current_mesh);
    // One renderer per mesh shown: a refining mesher leaves snapshots of several meshes.
    std::map<const Mesh*, std::unique_ptr<SceneRenderer>> renderers;
    std::vector<long> iterations = show.iterations.empty() ? std::vector<long>{-1} : show.iterations;
    for (long it : iterations) {
        std::shared_ptr<const Snapshot> snapshot = it < 0 ? (st.begun ? driver.latest() : nullptr) : nullptr;
        if (it >= 0) {
            const auto found = st.captured.find(it);
            if (found == st.captured.end())
                throw UserError(step.where + ": show.iterations: iteration " + std::to_string(it) +
                                " was not reached (the solve stopped at " + std::to_string(driver.summary().iterations) + ")");
            snapshot = found->second;
        }
        const Mesh& mesh = snapshot && snapshot->mesh ? *snapshot->mesh : current_mesh;  // the mesh of that iteration
        auto& renderer_slot = renderers[&mesh];
        if (!renderer_slot) renderer_slot = std::make_unique<SceneRenderer>(mesh);
        const SceneRenderer& renderer = *renderer_slot;
        std::vector<Rgb> radiosity;
        // What the views show: a solver's display-only estimate when it has one (southwell:ambient).
        if (snapshot) radiosity = snapshot->display_radiosity.empty() ? snapshot->radiosity : snapshot->display_radiosity;
        else
            for (const Element& e : mesh.elements) radiosity.push_back(e.emission);  // before a solve: B = E
        Shader shade;
        std::shared_ptr<std::vector<LinkPatch>> links;  // colouring links: the picked element's
        if (show.colouring == "radiosity" && show.display != "smooth" && show.display != "flat") {
            // A display kernel: B(x) as it reconstructs it at the ray's hit point (e.g. final gathering).
            auto values = std::make_shared<std::vector<Rgb>>(radiosity);
            std::shared_ptr<Display> display = chooseDisplay(show.display, step.where).create();
            RunContext context;
            context.cancel = options_.cancel;
            context.seed = lesson_.seed;
            context.threads = lesson_.threads;
            display->prepare(mesh, *values, context);
            shade = [values, display, exposure](long e, const Vec3& p, std::uint64_t key) {
                return toneMap(display->radiosityAt(e, p, key), exposure);
            };
        } else if (show.colouring == "radiosity" && show.display == "smooth") {
            auto vertex = std::make_shared<std::vector<Rgb>>(vertexAveraged(mesh, radiosity));
            shade = [&mesh, vertex, exposure](long e, const Vec3& p, std::uint64_t) {
                return toneMap(interpolateInElement(mesh, e, *vertex, p), exposure);  // Gouraud: vertex averages interpolated
            };
        } else if (show.colouring == "radiosity") {
            auto values = std::make_shared<std::vector<Rgb>>(radiosity);
            shade = [values, exposure](long e, const Vec3&, std::uint64_t) { return toneMap((*values)[std::size_t(e)], exposure); };
        } else if (show.colouring == "elements") {
            shade = [](long e, const Vec3&, std::uint64_t) {
                // A pastel colour per element from a hash of its id, so that neighbours differ.
                std::uint64_t h = std::uint64_t(e) * 0x9E3779B97F4A7C15ull;
                h ^= h >> 29;
                return Rgb(0.45 + 0.5 * double(h & 0xFF) / 255.0, 0.45 + 0.5 * double((h >> 8) & 0xFF) / 255.0,
                           0.45 + 0.5 * double((h >> 16) & 0xFF) / 255.0);
            };
        } else if (show.colouring == "error_estimate") {
            // The mesher's own error estimate (a refining mesher's split criterion), 0 to its largest.
            auto values = std::make_shared<std::vector<double>>(driver.mesherErrorEstimate(mesh, radiosity));
            if (values->empty()) throw UserError(step.where + ": colouring error_estimate needs a mesher that estimates its error (adaptive)");
            const double largest = *std::max_element(values->begin(), values->end());
            shade = [values, largest](long e, const Vec3&, std::uint64_t) {
                return falseColour(largest > 0 ? std::sqrt((*values)[std::size_t(e)] / largest) : 0.0);
            };
        } else if (show.colouring == "unshot") {
            if (!snapshot || snapshot->unshot.empty())
                throw UserError(step.where + ": colouring unshot needs a shooting solver (southwell) that has begun");
            auto values = std::make_shared<std::vector<double>>();
            double largest = 0.0;
            for (const Rgb& d : snapshot->unshot) values->push_back(d.r + d.g + d.b), largest = std::max(largest, values->back());
            shade = [values, largest](long e, const Vec3&, std::uint64_t) {
                return falseColour(largest > 0 ? std::sqrt((*values)[std::size_t(e)] / largest) : 0.0);
            };
        } else if (show.colouring == "links") {
            // The links the picked element gathers through (Driver::interactions: its own and its
            // ancestors'): each source node filled in its link's level colour over the dimmed
            // solution, the element white; the lines are drawn over the image below.
            if (!snapshot || std::size_t(st.picked) >= mesh.size())
                throw UserError(step.where + ": colouring links needs a solve and a picked element of it");
            links = std::make_shared<std::vector<LinkPatch>>();
            for (const Interaction& link : driver.interactions(std::size_t(st.picked))) {
                LinkPatch patch;
                patch.polygon = link.source;
                patch.level = std::max(link.source_level, link.receiver_level);
                for (std::size_t k = 0; k < link.source.size(); ++k) {
                    const Vec3& a = link.source[k];
                    const Vec3& b = link.source[(k + 1) % link.source.size()];
                    patch.normal += glm::cross(a, b);  // Newell's normal
                    patch.centre += a;
                }
                patch.normal = glm::normalize(patch.normal);
                patch.centre /= double(link.source.size());
                links->push_back(std::move(patch));
            }
            if (links->empty()) throw UserError(step.where + ": colouring links: " + driver.solver().entry->name +
                                                " lists no links for element " + std::to_string(st.picked) + " (a hierarchical solver does)");
            auto values = std::make_shared<std::vector<Rgb>>(radiosity);
            const long picked = st.picked;
            const auto patches = links;
            shade = [values, patches, picked, exposure](long e, const Vec3& p, std::uint64_t) {
                if (e == picked) return Rgb(1.0);
                int level = -1;  // the finest link whose source node holds p
                for (const LinkPatch& patch : *patches) {
                    if (patch.level <= level || std::abs(glm::dot(p - patch.centre, patch.normal)) > 1e-4) continue;
                    bool inside = true;
                    for (std::size_t k = 0; k < patch.polygon.size() && inside; ++k) {
                        const Vec3& a = patch.polygon[k];
                        const Vec3& b = patch.polygon[(k + 1) % patch.polygon.size()];
                        inside = glm::dot(glm::cross(b - a, p - a), patch.normal) >= -1e-9;
                    }
                    if (inside) level = patch.level;
                }
                const Rgb base = toneMap((*values)[std::size_t(e)], exposure) * 0.35;
                if (level < 0) return base;
                const fig::Colour c = levelColour(level);
                return base * 0.3 + Rgb(c[0], c[1], c[2]) * (0.7 / 255.0);
            };
        } else {  // form_factors: F_ij / A_j of the picked element i, the picked element white
            FormFactorMatrix& matrix = driver.formFactors();
            const auto row = matrix.row(std::size_t(st.picked));
            auto values = std::make_shared<std::vector<double>>(mesh.size());
            double largest = 0.0;
            for (std::size_t j = 0; j < mesh.size(); ++j)
                (*values)[j] = row[j] / mesh.elements[j].area, largest = std::max(largest, (*values)[j]);
            const long picked = st.picked;
            shade = [values, largest, picked](long e, const Vec3&, std::uint64_t) {
                if (e == picked) return Rgb(1.0);
                return falseColour(largest > 0 ? std::sqrt((*values)[std::size_t(e)] / largest) : 0.0);
            };
        }
        Tile tile;
        tile.image = renderer.render(settings, shade);
        if (links) {
            // A line from the picked element's centre to each source node's, in its level's colour,
            // and a legend of the levels.
            fig::Canvas canvas(tile.image.width, tile.image.height);
            canvas.blit(0, 0, tile.image.width, tile.image.height, tile.image.rgb);
            const auto from = projectToImage(settings, mesh.elements[std::size_t(st.picked)].centroid);
            std::map<int, int> count;
            for (const LinkPatch& patch : *links) {
                ++count[patch.level];
                const auto to = projectToImage(settings, patch.centre);
                if (!from || !to) continue;
                fig::Stroke stroke;
                stroke.colour = levelColour(patch.level);
                stroke.width = 1.2;
                stroke.opacity = 0.7;
                canvas.drawLine(*from, *to, stroke);
            }
            if (from) canvas.drawMarker(fig::Marker::circle, *from, 7.0, {255, 255, 255}, {0, 0, 0}, 1.0);
            fig::TextStyle style;
            style.size = 13;
            style.colour = {235, 235, 235};
            double y = 18.0;
            for (const auto& [level, links_at] : count) {
                canvas.fillRect({8.0, y - 10.0, 20.0, y + 2.0}, levelColour(level));
                char line[96];
                std::snprintf(line, sizeof line, "%s %d: %d %s", say(lang, "level", "úroveň"), level, links_at,
                              say(lang, links_at == 1 ? "link" : "links", links_at == 1 ? "vazba" : links_at < 5 ? "vazby" : "vazeb"));
                canvas.drawText(line, {26.0, y}, style);
                y += 17.0;
            }
            tile.image.rgb = canvas.rgb8();
        }
        // A series names its run; the step's title names a single run.
        tile.caption = step.series.empty() ? "" : run_caption;
        if (it >= 0) tile.caption += (tile.caption.empty() ? "" : ", ") + std::string(say(lang, "iteration ", "iterace ")) + std::to_string(it);
        tiles.push_back(std::move(tile));
    }
    return tiles;
}

// The chart of a step's measured series (show.chart): each y against x, and the fitted power
// laws where the step asks for them. Throws UserError naming the step when a series is missing.
fig::Chart measuredChart(const Step& step, const std::map<std::string, Value>& values, Language lang) {
    const Show& show = step.show;
    if (!show.chart) throw UserError(step.where + ": the step shows no chart");
    for (const std::string& name : show.chart->y)
        if (!values.count(name)) throw UserError(step.where + ": show.chart: '" + name + "' is not measured yet");
    if (!values.count(show.chart->x)) throw UserError(step.where + ": show.chart: '" + show.chart->x + "' is not measured yet");
    const ChartSpec& spec = *show.chart;
    fig::Chart chart;
    chart.title = spec.title.empty() ? (show.title.empty() ? "" : show.title.in(lang)) : spec.title.in(lang);
    chart.x_label = spec.x_label.empty() ? spec.x : spec.x_label.in(lang);
    chart.y_label = spec.y_label.empty() ? spec.y.front() : spec.y_label.in(lang);
    chart.log_x = spec.log_x;
    chart.log_y = spec.log_y;
    const std::vector<double>& x = values.at(spec.x).numbers;
    for (std::size_t s = 0; s < spec.y.size(); ++s) {
        const std::vector<double>& y = values.at(spec.y[s]).numbers;
        fig::Series series;
        series.label = spec.y[s];
        series.colour = fig::paletteColour(s);
        series.line = true;
        series.x = x;
        series.y = y;
        chart.series.push_back(series);
        if (spec.fit) {
            // The fitted power law y = exp(a) x^b over the measured range of x.
            const double b = logLogSlope(x, y, step.where + ": show.chart.fit");
            const double a = logLogIntercept(x, y, step.where + ": show.chart.fit");
            const double lo = *std::min_element(x.begin(), x.end()), hi = *std::max_element(x.begin(), x.end());
            fig::Series fit;
            char label[96];
            std::snprintf(label, sizeof label, "%s %s %.2f", spec.y[s].c_str(), say(lang, "fit, slope", "proložení, sklon"), b);
            fit.label = label;
            fit.colour = series.colour;
            fit.markers = false;
            fit.line = true;
            fit.dashed = true;
            fit.line_width = 1.5;
            for (double t : {lo, hi}) {
                fit.x.push_back(t);
                fit.y.push_back(std::exp(a + b * std::log(t)));
            }
            chart.series.push_back(fit);
        }
    }
    return chart;
}

void LessonRunner::drawFigures(std::size_t k, const std::vector<std::vector<Tile>>& tiles,
                               const std::vector<RunHistory>& histories, StepOutcome& result) {
    const Step& step = lesson_.steps[k];
    const Show& show = step.show;
    const Language lang = options_.language;
    fs::create_directories(options_.figures);
    const std::string prefix = "step" + std::to_string(k + 1) + "_";
    auto has = [&](const char* view) { return std::find(show.views.begin(), show.views.end(), view) != show.views.end(); };

    if (!tiles.empty() && !tiles.front().empty()) {
        // A montage: a row per run, a column per iteration shown, each tile captioned above.
        // A series with one image per run: the runs side by side in one row.
        std::vector<std::vector<Tile>> grid = tiles;
        if (tiles.size() > 1 && std::all_of(tiles.begin(), tiles.end(), [](const auto& row) { return row.size() == 1; })) {
            grid.assign(1, {});
            for (const auto& row : tiles) grid[0].push_back(row[0]);
        }
        bool captions = false;
        for (const auto& row : grid)
            for (const Tile& t : row) captions = captions || !t.caption.empty();
        const int gap = 10, band = captions ? 30 : 0;
        const int w = grid.front().front().image.width, h = grid.front().front().image.height;
        std::size_t columns = 0;
        for (const auto& row : grid) columns = std::max(columns, row.size());
        const int width = int(columns) * (w + gap) + gap, height = int(grid.size()) * (h + band + gap) + gap;
        fig::Canvas canvas(width, height);
        fig::TextStyle style;
        style.size = 17;
        style.align = fig::Align::centre;
        for (std::size_t r = 0; r < grid.size(); ++r)
            for (std::size_t c = 0; c < grid[r].size(); ++c) {
                const int x = gap + int(c) * (w + gap), y = gap + int(r) * (h + band + gap);
                if (!grid[r][c].caption.empty()) canvas.drawText(grid[r][c].caption, {x + 0.5 * w, y + band - 9.0}, style);
                canvas.blit(x, y + band, w, h, grid[r][c].image.rgb);
            }
        fig::Image image{width, height, canvas.rgb8()};
        const std::string file = prefix + "scene.png";
        const std::string caption = show.title.empty() ? say(lang, "The scene", "Scéna") : show.title.in(lang);
        fig::writeImagePng(options_.figures / file, image, caption);
        result.figures.push_back({file, caption});
    }
    if (has("convergence")) {
        std::vector<RunHistory> shown;
        if (show.runs.empty()) shown = histories;
        for (const std::string& label : show.runs) {
            const auto it = state_->histories.find(label);
            if (it == state_->histories.end())
                throw UserError(step.where + ": show.runs: no run labelled '" + label + "' has been run");
            shown.insert(shown.end(), it->second.begin(), it->second.end());
        }
        fig::Chart chart;
        // The step's title names its scene images when there are any.
        chart.title = show.title.empty() || !tiles.empty() ? say(lang, "Residual against iteration", "Reziduum v závislosti na iteraci")
                                                           : show.title.in(lang);
        chart.x_label = say(lang, "iteration", "iterace");
        chart.y_label = say(lang, "relative residual", "relativní reziduum");
        chart.log_y = true;
        for (std::size_t s = 0; s < shown.size(); ++s) {
            fig::Series series;
            series.label = shown[s].caption;
            series.colour = fig::paletteColour(s);
            series.line = true;
            series.markers = shown[s].records.size() <= 40;
            for (const ConvergenceRecord& r : shown[s].records) {
                series.x.push_back(double(r.iteration));
                series.y.push_back(r.residual);
            }
            chart.series.push_back(series);
        }
        const std::string file = prefix + "convergence.png";
        fig::writeChartPng(options_.figures / file, chart);
        result.figures.push_back({file, chart.title});
    }
    if (show.chart) {
        const fig::Chart chart = measuredChart(step, outcome_.values, lang);
        const std::string file = prefix + "chart.png";
        fig::writeChartPng(options_.figures / file, chart);
        result.figures.push_back({file, chart.title.empty() ? chart.y_label : chart.title});
    }
}

}  // namespace rad::lessons
