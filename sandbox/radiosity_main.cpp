// `radiosity`: the headless front end of the sandbox.
//
//   radiosity solve SCENE [--mesher SPEC] [--form-factors SPEC] [--solver SPEC]
//                         [--out DIR] [--snapshot-every K] [--seed N] [--threads N]
//                         [--force] [--quiet] [--write-form-factors] [--memory-budget GB]
//                         [--reference FILE|none] [--snapshots] [--display SPEC]
//   radiosity reference SCENE [--out FILE] [--seed N] [--probes N] [--paths-per-probe N] ...
//   radiosity study STUDY.json [--out DIR]   (or a quick grid: --scene S --mesher ... --solver ...)
//   radiosity render OUT_DIR [--display SPEC] [--camera ...] [--size WxH] [--out FILE.png]
//   radiosity export OUT_DIR FILE.glb|FILE.gltf|FILE.html [--display SPEC] [--iterations K,K,...|all]
//                    [--lang en|cs] [--compare B_DIR]   (cli/export_command.h)
//   radiosity kernels
//   radiosity info SCENE [--mesher SPEC]
//   radiosity new-kernel STAGE NAME [--dir DIR]   (a starter for a student's kernel: cli/new_kernel.h)
//   radiosity new-kernel --exercise NAME [--dir DIR]   (an exercise copied out of the tree: cli/new_kernel.h)
//   radiosity check STAGE:NAME[:params]           (its conformance properties: cli/check_command.h)
//   --plugin FILE.so on any subcommand loads a kernel plug-in first (core/plugin.h)
//
// Exit status: 0 success (also when max_iterations ends a run early: a warning says so),
// 2 anything the user must fix (one line naming the file, and line, and what is wrong; no
// output folder is left behind), 3 numerical failure, 4 internal error.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <random>

#include <CLI/CLI.hpp>

#include <sys/resource.h>

#include "accuracy/error_measure.h"
#include "accuracy/path_tracer.h"
#include "cli/check_command.h"
#include "cli/export_command.h"
#include "cli/interrupt.h"
#include "cli/lesson_command.h"
#include "cli/new_kernel.h"
#include "cli/progress.h"
#include "cli/render_command.h"
#include "cli/study.h"
#include "core/display.h"
#include "core/driver.h"
#include "core/geometry.h"
#include "core/plugin.h"
#include "io/output.h"
#include "meshers/uniform.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;
using namespace rad;
using rad::cli::ProgressLine;

namespace {

double cpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// The scene's reference: --reference FILE, or reference.json beside the scene; checked
// against the scene's hash (a reference of another version of the scene is not used).
std::optional<Reference> findReference(const Scene& scene, const std::string& given, const RunContext& context) {
    if (given == "none") return std::nullopt;
    const fs::path file = given.empty() ? defaultReferencePath(scene) : fs::path(given);
    if (given.empty() && !fs::exists(file)) return std::nullopt;
    Reference reference = readReference(file);
    if (reference.scene_hash != hashScene(scene)) {
        const std::string message = file.string() + ": computed for another version of " + scene.path +
                                    " (scene hash " + reference.scene_hash + ", now " + hashScene(scene) +
                                    "); recompute it with `radiosity reference`";
        if (!given.empty()) throw UserError(message);
        context.warning(message + "; no error is measured");
        return std::nullopt;
    }
    return reference;
}

struct SolveOptions {
    std::string scene, mesher, form_factors, solver, out = "radiosity-out", effects = "auto";
    std::string reference;  // "": reference.json beside the scene if there; "none": no error measure
    std::string display;    // "": the probes read through Gouraud display; else that display kernel's SPEC
    bool snapshots = false;  // write the snapshot series (also implied by --snapshot-every)
    long snapshot_every = 0;
    std::uint64_t seed = 1;
    int threads = 0;
    bool force = false, quiet = false, write_form_factors = false;
    double memory_budget_gb = 0;
};

std::string pick(const std::string& command_line, const std::optional<std::string>& from_scene,
                 const char* fallback) {
    if (!command_line.empty()) return command_line;
    if (from_scene) return *from_scene;
    return fallback;
}

nlohmann::json paramsJson(const Params& params) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& entry : params.values())  // (a structured binding: clang 14 cannot capture it)
        std::visit([&](const auto& v) { out[entry.first] = v; }, entry.second);
    return out;
}

template <class Interface>
nlohmann::json kernelJson(const StageChoice<Interface>& choice) {
    return {{"name", choice.entry->name}, {"parameters", paramsJson(choice.params)}, {"spec", choice.spec()}};
}

// The output folder is built under a temporary name beside DIR and renamed when complete.
class StagingFolder {
public:
    StagingFolder(const fs::path& target, bool force) : target_(target), force_(force) {
        if (fs::exists(target_) && !fs::is_directory(target_))
            throw UserError(target_.string() + ": exists and is not a folder (--out names a folder)");
        if (fs::exists(target_) && !force_)
            throw UserError(target_.string() + ": already exists (use --force to replace it)");
        const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
        if (!fs::is_directory(parent)) throw UserError(parent.string() + ": no such folder for --out");
        std::random_device random;
        staging_ = parent / ("." + target_.filename().string() + ".partial-" + std::to_string(random() % 1000000));
        std::error_code error;
        if (!fs::create_directory(staging_, error))
            throw UserError(target_.string() + ": cannot write here (" + error.message() + ")");
        fs::create_directory(staging_ / "snapshots", error);
    }
    ~StagingFolder() {
        if (!committed_) {
            std::error_code ignored;
            fs::remove_all(staging_, ignored);
        }
    }
    const fs::path& path() const { return staging_; }
    void commit() {
        std::error_code error;
        if (fs::exists(target_)) fs::remove_all(target_, error);
        fs::rename(staging_, target_, error);
        if (error) throw UserError(target_.string() + ": cannot create (" + error.message() + ")");
        committed_ = true;
    }

private:
    fs::path target_, staging_;
    bool force_, committed_ = false;
};

int solve(const SolveOptions& options) {
    const auto wall_start = std::chrono::steady_clock::now();
    auto scene = std::make_shared<Scene>(loadScene(options.scene));
    const auto mesher = chooseKernel<Mesher>(pick(options.mesher, scene->pipeline.mesher, DefaultKernels::mesher),
                                             options.mesher.empty() ? scene->pipeline.where(scene->path, "mesher") : "--mesher");
    const auto form_factors = chooseKernel<FormFactorKernel>(
        pick(options.form_factors, scene->pipeline.form_factors, DefaultKernels::form_factors),
        options.form_factors.empty() ? scene->pipeline.where(scene->path, "form_factors") : "--form-factors");
    const auto solver = chooseKernel<Solver>(pick(options.solver, scene->pipeline.solver, DefaultKernels::solver),
                                             options.solver.empty() ? scene->pipeline.where(scene->path, "solver") : "--solver");

    // The display kernel the error's probes are read through (e.g. final gathering): checked
    // before anything is computed; its time (preparing it, evaluating it at every probe) is
    // the run's "display" time, part of the total, like the path tracer's time at those probes.
    std::optional<DisplayChoice> display_choice;
    if (!options.display.empty()) display_choice = chooseDisplay(options.display, "--display");

    StagingFolder folder(options.out, options.force);

    std::vector<std::string> warnings = scene->warnings;
    for (const std::string& w : scene->warnings)
        if (!options.quiet) std::cerr << "warning: " << w << '\n';
    ProgressLine progress(options.quiet);
    RunContext context;
    context.cancel = cli::interruptToken();
    context.full_computation = options.effects == "all";
    context.progress = [&](const std::string& stage, double fraction) { progress(stage, fraction); };
    context.warn = [&](const std::string& message) {
        warnings.push_back(message);
        if (!options.quiet) std::cerr << "warning: " << message << '\n';
    };
    DriverOptions driver_options;
    driver_options.seed = options.seed;
    driver_options.threads = options.threads;
    driver_options.snapshot_every = options.snapshot_every;
    driver_options.memory_budget_bytes = options.memory_budget_gb * 1e9;
    Driver driver(scene, driver_options, context);
    driver.setMesher(mesher);
    driver.setFormFactors(form_factors);
    driver.setSolver(solver);

    const std::optional<Reference> reference = findReference(*scene, options.reference, context);
    driver.checkPredictedSize(true);  // refuse a mesh that cannot fit before building it
    driver.mesh();

    // Every snapshot the driver publishes becomes snapshots/iteration_NNNNNN.vtp.
    std::vector<std::pair<double, std::string>> series;
    const bool write_snapshots = options.snapshots || options.snapshot_every > 0;
    if (write_snapshots) driver.addObserver([&](const std::shared_ptr<const Snapshot>& snapshot) {
        char name[64];
        std::snprintf(name, sizeof name, "snapshots/iteration_%06ld.vtp", snapshot->iteration);
        if (!series.empty() && series.back().second == name) return;
        writeVtp(folder.path() / name, *snapshot->mesh, *snapshot);  // the mesh of that iteration
        series.emplace_back(double(snapshot->iteration), name);
    });

    const SolveSummary summary = driver.solve();
    if (!summary.converged) {
        char line[160];
        std::snprintf(line, sizeof line, "did not converge after %ld iterations, residual %.3g", summary.iterations,
                      summary.residual);
        context.warning(line);
    }

    const auto final_snapshot = driver.latest();
    const Mesh& mesh = *final_snapshot->mesh;  // the last mesh, when the mesher refined it
    FormFactorMatrix* matrix = driver.builtFormFactors();  // none for a method that stores no F
    const auto output_start = std::chrono::steady_clock::now();
    writeElementsCsv(folder.path() / "elements.csv", mesh, final_snapshot->radiosity, final_snapshot->standard_error);
    writeConvergenceCsv(folder.path() / "convergence.csv", driver.convergence());
    // No form factors at all when the analysis showed B = E (nothing emits or reflects).
    const Effects& effects = driver.effects();
    const bool needs_matrix = effects.emitters.simulated && effects.interreflection.simulated;
    const bool write_matrix = needs_matrix && options.write_form_factors;
    if (write_matrix && matrix) writeMatrixMarket(folder.path() / "form_factors.mtx", *matrix);
    writeVtp(folder.path() / "solution.vtp", mesh, *final_snapshot);
    if (write_snapshots) writePvd(folder.path() / "snapshots.pvd", series);
    std::optional<ErrorReport> error;
    double display_s = 0.0;
    nlohmann::json display_statistics = nlohmann::json::object();
    if (reference && display_choice) {
        const auto display_start = std::chrono::steady_clock::now();
        const std::unique_ptr<Display> display = display_choice->create();
        RunContext display_context;
        display_context.seed = options.seed;
        display_context.threads = options.threads;
        display->prepare(mesh, final_snapshot->radiosity, display_context);
        error = measureError(mesh, final_snapshot->radiosity, *reference, *display);
        display_statistics = display->statistics();
        display_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - display_start).count();
    } else if (reference) {
        error = measureError(mesh, final_snapshot->radiosity, *reference);
    } else if (display_choice) {
        context.warning("--display " + options.display +
                        ": the scene has no reference, so no probe is read through it (`radiosity render "
                        "--display` shows a solution through it)");
    }

    nlohmann::json run;
    run["schema_version"] = 1;
    run["scene"] = {{"name", scene->name}, {"path", scene->path}};
    run["kernels"] = {{"mesher", kernelJson(driver.mesher())},
                      {"form_factors", kernelJson(driver.formFactorKernel())},
                      {"solver", kernelJson(driver.solver())}};
    if (display_choice)
        run["kernels"]["display"] = {{"name", display_choice->entry->name},
                                     {"parameters", paramsJson(display_choice->params)},
                                     {"statistics", display_statistics}};
    run["effects"] = effects.toJson();
    run["seed"] = options.seed;
    run["threads"] = options.threads;
    run["elements"] = mesh.size();
    const auto now = std::chrono::steady_clock::now();
    const double output_s = std::chrono::duration<double>(now - output_start).count();
    const double wall_s = std::chrono::duration<double>(now - wall_start).count();
    run["times_s"] = {{"mesh", driver.times().mesh_s},
                      {"analysis", driver.times().analysis_s},
                      {"form_factors", driver.times().form_factors_s},
                      {"solve", driver.times().solve_s},
                      {"display", display_s},
                      {"output", output_s - display_s},
                      {"total_wall", wall_s},
                      {"total_cpu", cpuSeconds()}};
    run["form_factor_rows_computed"] = matrix ? matrix->rowsComputed() : 0;
    run["form_factor_statistics"] = matrix ? matrix->kernel().statistics() : nlohmann::json::object();
    run["solver_statistics"] = driver.solverStatistics();
    run["refinements"] = nlohmann::json::array();
    for (const RefinementRecord& r : driver.refinements())
        run["refinements"].push_back({{"iteration", r.iteration},
                                      {"elements_before", r.elements_before},
                                      {"elements_after", r.elements_after},
                                      {"mesh_s", r.mesh_s},
                                      {"form_factors_s", r.form_factors_s}});
    run["iterations"] = summary.iterations;
    run["converged"] = summary.converged;
    run["tolerance"] = summary.tolerance;
    run["residual"] = summary.residual;
    run["peak_memory_bytes"] = peakMemoryBytes();
    run["files"] = {"elements.csv", "convergence.csv", "solution.vtp"};
    if (write_snapshots) run["files"].push_back("snapshots.pvd");
    if (write_matrix && matrix) run["files"].push_back("form_factors.mtx");
    if (error) {
        run["error"] = error->toJson();
        run["error"]["reference"] = {{"file", options.reference.empty() ? defaultReferencePath(*scene).string()
                                                                         : options.reference},
                                     {"method", reference->method},
                                     {"scene_hash", reference->scene_hash}};
    }
    run["snapshots"] = series.size();
    run["warnings"] = warnings;
    auto out = openForWriting(folder.path() / "run.json");
    out << run.dump(2) << '\n';
    out.close();
    if (!out) throw UserError((folder.path() / "run.json").string() + ": write failed");
    folder.commit();
    if (!options.quiet) {
        char display_part[48] = "";
        if (display_choice && reference) std::snprintf(display_part, sizeof display_part, "display %.2f, ", display_s);
        char line[400];
        std::snprintf(line, sizeof line,
                      "%zu elements: %s after %ld iterations, residual %.3g; %.2f s (mesh %.2f, form factors %.2f, "
                      "solve %.2f, %soutput %.2f), peak %.0f MB; wrote %s",
                      mesh.size(), summary.converged ? "converged" : "stopped", summary.iterations, summary.residual,
                      wall_s, driver.times().mesh_s, driver.times().form_factors_s, driver.times().solve_s,
                      display_part,
                      output_s - display_s,
                      peakMemoryBytes() / 1e6, options.out.c_str());
        std::cerr << line << '\n';
        if (error) std::cerr << error->summaryLine() << '\n';
        else std::cerr << "error: not measured (no reference.json beside the scene; `radiosity reference` makes one)\n";
    }
    return 0;
}

struct ReferenceOptions {
    std::string scene, out;
    PathTracerOptions tracer;
    bool force = false, quiet = false;
};

// A closed scene (the path tracer saw no ray escape and none hit a back face, but for single
// precision at the cube's edges: at most one ray in a million) with one grey
// reflectance rho < 1 and one emission E everywhere has B = E / (1 - rho) at every point (the
// furnace): the exact values replace the estimates, which stay in the provenance as a check.
void useAnalyticValues(const Scene& scene, Reference& reference) {
    const nlohmann::json& p = reference.provenance;
    const double leaked = p.value("rays_escaped", 1.0) + p.value("rays_back_face", 1.0);
    if (!(leaked <= 1e-6 * p.value("rays_total", 0.0)) || scene.surfaces.empty()) return;
    const Surface& first = scene.surfaces.front();
    for (const Surface& s : scene.surfaces)
        if (s.reflectance != first.reflectance || s.emitted_radiosity != first.emitted_radiosity) return;
    const Rgb rho = first.reflectance, e = first.emitted_radiosity;
    if (rho.r != rho.g || rho.g != rho.b || !(rho.r < 1.0)) return;
    const Rgb exact = e / (1.0 - rho.r);  // B = E + rho B
    double worst_deviation = 0.0;  // of the path tracer, in its own standard errors
    for (ReferenceSurface& s : reference.surfaces) {
        for (int c = 0; c < 3; ++c)
            if (s.standard_error[c] > 0) worst_deviation = std::max(worst_deviation, std::abs(s.mean[c] - exact[c]) / s.standard_error[c]);
        s.mean = exact;
        s.standard_error = Rgb(0.0);
    }
    for (ReferenceProbe& probe : reference.probes) {
        probe.radiosity = exact;
        probe.standard_error = Rgb(0.0);
    }
    reference.provenance["path_tracer_method"] = reference.method;
    reference.provenance["path_tracer_worst_deviation_in_standard_errors"] = worst_deviation;
    reference.method = "analytic: a closed scene with uniform grey rho and uniform E, B = E / (1 - rho) everywhere";
}

// `radiosity reference SCENE --out FILE`: the scene's mesh-independent reference by path tracing.
int reference(const ReferenceOptions& options) {
    const Scene scene = loadScene(options.scene);
    const fs::path out = options.out.empty() ? defaultReferencePath(scene) : fs::path(options.out);
    if (fs::exists(out) && !options.force) throw UserError(out.string() + ": already exists (use --force to replace it)");
    if (out.has_parent_path() && !fs::is_directory(out.parent_path()))
        throw UserError(out.parent_path().string() + ": no such folder for --out");
    ProgressLine progress(options.quiet);
    RunContext context;
    context.cancel = cli::interruptToken();
    context.progress = [&](const std::string& stage, double fraction) { progress(stage, fraction); };
    context.warn = [&](const std::string& message) {
        if (!options.quiet) std::cerr << "warning: " << message << '\n';
    };
    bool emits = false;
    for (const Surface& surface : scene.surfaces) emits = emits || surface.emitted_radiosity != Rgb(0.0);
    if (!emits)
        context.warning(scene.path + ": nothing emits light in this scene, so its reference is B = 0 everywhere "
                                     "(add an emitter: Ke in the MTL, or emitted_radiance in a JSON scene)");
    Reference result = computeReference(scene, options.tracer, context);
    useAnalyticValues(scene, result);
    writeReference(out, result);
    if (!options.quiet) {
        double worst = 0.0;
        std::string worst_name;
        for (const ReferenceSurface& s : result.surfaces)
            for (int c = 0; c < 3; ++c)
                if (s.mean[c] > 0.0 && s.standard_error[c] / s.mean[c] > worst)
                    worst = s.standard_error[c] / s.mean[c], worst_name = s.name;
        double probe_noise = 0.0;
        for (const ReferenceProbe& p : result.probes) {
            const double sum = p.radiosity.r + p.radiosity.g + p.radiosity.b;
            if (sum > 0.0) probe_noise += (p.standard_error.r + p.standard_error.g + p.standard_error.b) / sum;
        }
        if (!result.probes.empty()) probe_noise /= double(result.probes.size());
        std::fprintf(stderr, "%zu surfaces, %zu probes: worst relative standard error %.3g%% (%s), probes %.3g%% on "
                             "average; %.1f s; wrote %s\n",
                     result.surfaces.size(), result.probes.size(), 100.0 * worst,
                     worst_name.empty() ? "exact" : worst_name.c_str(),
                     100.0 * probe_noise, result.provenance.value("time_s", 0.0), out.string().c_str());
    }
    return 0;
}

template <class Interface>
void printStage(const char* title) {
    std::cout << title << " (reference: " << Interface::kReference << ")\n";
    for (const auto& [name, entry] : registry<Interface>().entries()) {
        const LoadedPlugin* plugin = pluginOf(Interface::kStage, name);
        std::cout << "  " << name << (name == Interface::kReference ? " [reference]" : "")
                  << (plugin ? " [plug-in " + plugin->file + "]" : std::string()) << "  - " << entry.summary << '\n';
        for (const ParamSpec& p : entry.params)
            std::cout << "      " << p.name << " (" << typeName(p.type) << ", default " << toString(p.default_value)
                      << ", " << describeRange(p) << "): " << p.doc << '\n';
    }
}

int listKernels() {
    printStage<Mesher>("meshers (--mesher)");
    printStage<FormFactorKernel>("form factors (--form-factors)");
    printStage<Solver>("solvers (--solver)");
    printStage<Display>("displays (radiosity render --display)");
    std::cout << "Select a kernel as NAME or NAME:key=value,key=value.\n";
    return 0;
}

int info(const std::string& path, const std::string& mesher_spec) {
    const Scene scene = loadScene(path);
    std::cout << "scene " << scene.name << " (" << scene.path << ")\n";
    if (!scene.description.empty()) std::cout << scene.description << "\n";
    // Areas and powers in SI: coordinates are in the declared unit (metres when none is declared),
    // radiosity in W/m^2 whatever the unit, so an area of A units^2 is A m^2 square metres.
    const double metres = scene.units.empty() ? 1.0 : metresPerUnit(scene.units);
    const double m2 = metres * metres;
    const std::string unit = scene.units.empty() ? "scene units" : scene.units;
    if (scene.units.empty()) std::printf("units: none declared, coordinates taken as metres\n");
    else std::printf("units: %s (1 %s = %g m); areas below in m^2, powers in W\n", scene.units.c_str(),
                     scene.units.c_str(), metres);
    std::vector<double> area(scene.surfaces.size(), 0.0);
    std::vector<int> count(scene.surfaces.size(), 0);
    for (const InputPolygon& p : scene.polygons) {
        area[std::size_t(p.surface)] += m2 * polygonArea(p.vertices);
        ++count[std::size_t(p.surface)];
    }
    double total = 0, emitted = 0;
    std::printf("%-20s %8s %12s  %-24s %-24s\n", "surface", "polygons", "area m^2", "reflectance",
                "emitted radiosity W/m^2");
    for (std::size_t s = 0; s < scene.surfaces.size(); ++s) {
        const Surface& surface = scene.surfaces[s];
        char rho[64], e[64];
        std::snprintf(rho, sizeof rho, "%.4g %.4g %.4g", surface.reflectance.r, surface.reflectance.g, surface.reflectance.b);
        std::snprintf(e, sizeof e, "%.4g %.4g %.4g", surface.emitted_radiosity.r, surface.emitted_radiosity.g,
                      surface.emitted_radiosity.b);
        std::printf("%-20s %8d %12.6g  %-24s %-24s\n", surface.name.c_str(), count[s], area[s], rho, e);
        total += area[s];
        emitted += area[s] * (surface.emitted_radiosity.r + surface.emitted_radiosity.g + surface.emitted_radiosity.b);
    }
    std::printf("%zu surfaces, %zu polygons, total area %.6g m^2, emitted power %.6g W (sum over channels)\n",
                scene.surfaces.size(), scene.polygons.size(), total, emitted);
    std::size_t emitters = 0;
    for (const Surface& s : scene.surfaces) emitters += s.emitted_radiosity != Rgb(0.0);
    std::printf("emitters: %zu\n", emitters);
    auto scene_ptr = std::make_shared<Scene>(scene);
    Driver driver(scene_ptr, {}, {});
    driver.setMesher(chooseKernel<Mesher>(pick(mesher_spec, scene.pipeline.mesher, DefaultKernels::mesher),
                                          mesher_spec.empty() ? scene.pipeline.where(scene.path, "mesher") : "--mesher"));
    driver.checkPredictedSize(false);  // `info` never builds a mesh it cannot afford
    const StageChoice<Mesher>& mesher = driver.mesher();
    std::string edge;  // the uniform mesher's max_edge = 0: the edge its elements target gives
    if (mesher.entry->name == "uniform" && mesher.params.real("max_edge") == 0.0) {
        char text[160];
        std::snprintf(text, sizeof text, " (max_edge from elements=%lld: %.4g %s)",
                      (long long)mesher.params.integer("elements"), uniformMeshEdge(scene, mesher.params), unit.c_str());
        edge = text;
    }
    std::printf("elements with %s%s: %zu\n", mesher.spec().c_str(), edge.c_str(), driver.mesh().size());
    std::printf("effects (what this scene needs simulated):\n");
    const Effects& effects = driver.effects();
    for (const auto& [name, decision] : {std::pair{"visibility", &effects.visibility}, std::pair{"color", &effects.color},
                                        std::pair{"interreflection", &effects.interreflection},
                                        std::pair{"emitters", &effects.emitters}})
        std::printf("  %-16s %-4s %s\n", name, decision->simulated ? "yes" : "no", decision->reason.c_str());
    if (scene.camera) std::printf("camera: yes\n");
    for (const std::string& w : scene.warnings) std::cout << "warning: " << w << '\n';
    return 0;
}

}  // namespace

// A kernel name registered twice (two files, or a copy left behind) is refused by the
// registry; say which, before anything runs.
template <class Interface>
bool reportDuplicateKernels() {
    for (const std::string& name : registry<Interface>().refusedDuplicates())
        std::cerr << "radiosity: two " << Interface::kStage << " kernels are registered as '" << name
                  << "'; rename one (the second was refused)\n";
    return registry<Interface>().refusedDuplicates().empty();
}

int main(int argc, char** argv) {
    cli::watchForInterrupts();
    const bool meshers_ok = reportDuplicateKernels<Mesher>();  // each reports its own duplicates
    const bool form_factors_ok = reportDuplicateKernels<FormFactorKernel>();
    const bool solvers_ok = reportDuplicateKernels<Solver>();
    const bool displays_ok = reportDuplicateKernels<Display>();
    if (!meshers_ok || !form_factors_ok || !solvers_ok || !displays_ok) return 4;
    try {
        argc = loadPluginsFromArguments(argc, argv);  // --plugin FILE.so, anywhere on the line
    } catch (const UserError& e) {
        std::cerr << "radiosity: " << e.what() << '\n';
        return 2;
    }
    CLI::App app{"radiosity: classical radiosity, step by step (mesh, form factors, solve)"};
    app.require_subcommand(1);
    std::vector<std::string> plugin_files;  // loaded above; declared here for --help
    app.add_option("--plugin", plugin_files, "load a kernel plug-in (FILE.so, repeatable; on any subcommand)");
    SolveOptions options;
    auto* solve_cmd = app.add_subcommand("solve", "solve a scene and write the results into a folder");
    solve_cmd->add_option("scene", options.scene, "scene file (.obj or .json)")->required();
    solve_cmd->add_option("--mesher", options.mesher, "mesher NAME[:key=value,...] (see `radiosity kernels`)");
    solve_cmd->add_option("--form-factors", options.form_factors, "form-factor kernel NAME[:key=value,...]");
    solve_cmd->add_option("--solver", options.solver, "solver NAME[:key=value,...]");
    solve_cmd->add_option("--out", options.out, "output folder (default radiosity-out)");
    solve_cmd->add_option("--snapshot-every", options.snapshot_every,
                          "write the snapshot series with a snapshot every K iterations (and the last)")
        ->check(CLI::NonNegativeNumber);
    solve_cmd->add_option("--seed", options.seed, "seed of the random kernels");
    solve_cmd->add_option("--threads", options.threads, "threads (default: every core)")->check(CLI::Range(0, 1024));
    solve_cmd->add_option("--effects", options.effects,
                          "auto: simulate only what the scene needs (default); all: force the full computation")
        ->check(CLI::IsMember({"auto", "all"}));
    solve_cmd->add_option("--reference", options.reference,
                          "reference of the scene for the error measure (default: reference.json beside the scene, "
                          "if there; none: no error)");
    solve_cmd->add_option("--display", options.display,
                          "display kernel NAME[:key=value,...] the error's probes are read through (default: Gouraud; "
                          "e.g. final_gather: one more bounce per probe, its time counted)");
    solve_cmd->add_flag("--snapshots", options.snapshots,
                        "write the snapshot series (iterations 0, 1, 2, 4, ... and the last; see --snapshot-every)");
    solve_cmd->add_flag("--force", options.force, "replace an existing output folder");
    solve_cmd->add_flag("--quiet", options.quiet, "no progress or warnings on stderr");
    solve_cmd->add_flag("--write-form-factors", options.write_form_factors,
                        "write the form-factor matrix (form_factors.mtx, Matrix Market)");
    solve_cmd->add_option("--memory-budget", options.memory_budget_gb,
                          "memory budget for the form-factor matrix, GB (default: half the physical memory)")
        ->check(CLI::PositiveNumber);
    ReferenceOptions ref_options;
    auto* ref_cmd = app.add_subcommand("reference", "a mesh-independent reference of a scene, by path tracing");
    ref_cmd->add_option("scene", ref_options.scene, "scene file (.obj or .json)")->required();
    ref_cmd->add_option("--out", ref_options.out, "reference file (default: reference.json beside the scene)");
    ref_cmd->add_option("--seed", ref_options.tracer.seed, "seed (the same seed gives the same file on any thread count)");
    ref_cmd->add_option("--threads", ref_options.tracer.threads, "threads (default: every core)")->check(CLI::Range(0, 1024));
    ref_cmd->add_option("--probes", ref_options.tracer.probes_per_surface, "probe points per surface (default 64)")
        ->check(CLI::Range(1, 100000));
    ref_cmd->add_option("--paths-per-probe", ref_options.tracer.paths_per_probe, "paths at each probe (default 4096)")
        ->check(CLI::Range(1L, 1L << 40));
    ref_cmd->add_option("--min-paths", ref_options.tracer.min_paths_per_surface,
                        "paths per surface for its area mean, at least (default 65536)")
        ->check(CLI::Range(1L, 1L << 40));
    ref_cmd->add_option("--max-paths", ref_options.tracer.max_paths_per_surface,
                        "paths per surface for its area mean, at most (default 16777216)")
        ->check(CLI::Range(1L, 1L << 40));
    ref_cmd->add_option("--target-error", ref_options.tracer.target_relative_error,
                        "relative standard error of each surface's mean to reach (default 0.003)")
        ->check(CLI::Range(1e-6, 1.0));
    ref_cmd->add_flag("--force", ref_options.force, "replace an existing file");
    ref_cmd->add_flag("--quiet", ref_options.quiet, "no progress on stderr");
    cli::StudyOptions study_options;
    auto* study_cmd = app.add_subcommand("study", "sweep kernels and parameters: time against error, Pareto front");
    cli::addStudyOptions(*study_cmd, study_options);
    cli::LessonOptions lesson_options;
    auto* lesson_cmd = app.add_subcommand("lesson", "run a lesson of lessons/ headless: its report, figures and claim");
    cli::addLessonOptions(*lesson_cmd, lesson_options);
    cli::RenderOptions render_options;
    auto* render_cmd = app.add_subcommand("render", "a solve output folder as a PNG, by rays, through a display kernel");
    cli::addRenderOptions(*render_cmd, render_options);
    cli::ExportOptions export_options;
    auto* export_cmd = app.add_subcommand("export", "a solve output folder as a glTF 2.0 bake (.glb, .gltf) or one web page (.html)");
    cli::addExportOptions(*export_cmd, export_options);
    app.add_subcommand("kernels", "list every kernel with its parameters");
    std::string info_scene, info_mesher;
    auto* info_cmd = app.add_subcommand("info", "surfaces, elements, areas, emitters, materials, warnings");
    info_cmd->add_option("scene", info_scene, "scene file")->required();
    info_cmd->add_option("--mesher", info_mesher, "mesher to count elements with");
    cli::NewKernelOptions new_kernel_options;
    auto* new_kernel_cmd = app.add_subcommand("new-kernel", "write a starter folder for a kernel built as a plug-in");
    cli::addNewKernelOptions(*new_kernel_cmd, new_kernel_options);
    cli::CheckCommandOptions check_options;
    auto* check_cmd = app.add_subcommand("check", "the conformance properties of a kernel: PASS or FAIL, with the numbers");
    cli::addCheckOptions(*check_cmd, check_options);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "radiosity: " << e.what() << " (see radiosity --help)\n";
        return 2;
    }
    try {
        if (*solve_cmd) return solve(options);
        if (*ref_cmd) return reference(ref_options);
        if (*study_cmd) return cli::runStudy(study_options, argv[0]);
        if (*lesson_cmd) return cli::runLessonCommand(lesson_options);
        if (*render_cmd) return cli::runRenderCommand(render_options);
        if (*export_cmd) return cli::runExportCommand(export_options);
        if (app.got_subcommand("kernels")) return listKernels();
        if (*info_cmd) return info(info_scene, info_mesher);
        if (*new_kernel_cmd) return cli::runNewKernelCommand(new_kernel_options);
        if (*check_cmd) return cli::runCheckCommand(check_options);
    } catch (const UserError& e) {
        std::cerr << "radiosity: " << e.what() << '\n';
        return 2;
    } catch (const Cancelled&) {
        std::cerr << "\nradiosity: interrupted (no output folder is left; a study resumes where it stopped)\n";
        return cli::kInterruptedExitStatus;
    } catch (const NumericalError& e) {
        std::cerr << "radiosity: numerical failure: " << e.what() << '\n';
        return 3;
    } catch (const std::bad_alloc&) {
        std::cerr << "radiosity: out of memory (try a coarser mesh)\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "radiosity: internal error: " << e.what() << '\n';
        return 4;
    }
    return 0;
}
