// `radiosity`: the headless front end of the sandbox.
//
//   radiosity solve SCENE [--mesher SPEC] [--form-factors SPEC] [--solver SPEC]
//                         [--out DIR] [--snapshot-every K] [--seed N] [--threads N]
//                         [--force] [--quiet] [--write-form-factors] [--memory-budget GB]
//   radiosity kernels
//   radiosity info SCENE [--mesher SPEC]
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

#include "core/driver.h"
#include "core/geometry.h"
#include "io/output.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;
using namespace rad;

namespace {

constexpr std::size_t kFormFactorFileLimit = 2048;  // write form_factors.mtx up to this N

// Progress: a line on stderr rewritten in place when stderr is a terminal; otherwise a line
// per 10% on stdout, with the rest of the run's log, so that stderr carries only warnings
// and errors (a failing run's stderr is its one-line error).
class ProgressLine {
public:
    explicit ProgressLine(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}
    void operator()(const std::string& stage, double fraction) {
        if (quiet_) return;
        std::lock_guard<std::mutex> lock(mutex_);
        const auto now = std::chrono::steady_clock::now();
        const int percent = int(fraction * 100.0);
        if (tty_) {
            if (stage == stage_ && percent == percent_ && fraction < 1.0) return;
            if (now - last_ < std::chrono::milliseconds(100) && fraction < 1.0 && stage == stage_) return;
            std::fprintf(stderr, "\r%-14s %3d%% ", stage.c_str(), percent);
            if (fraction >= 1.0) std::fprintf(stderr, "\n");
        } else {
            // Not a terminal: a line per 10%, and only for a stage that has run for a second
            // (so that a fast run, or an error right after meshing, prints nothing else).
            if (stage != started_stage_) {
                started_stage_ = stage;
                started_ = now;
            }
            if (now - started_ < std::chrono::seconds(1)) return;
            if (stage == stage_ && percent / 10 == percent_ / 10 && fraction < 1.0) return;
            if (stage == stage_ && percent == percent_) return;
            std::fprintf(stdout, "%s %d%%\n", stage.c_str(), percent);
            std::fflush(stdout);
        }
        std::fflush(stderr);
        stage_ = stage;
        percent_ = percent;
        last_ = now;
    }

private:
    bool quiet_, tty_;
    std::mutex mutex_;
    std::string stage_, started_stage_;
    int percent_ = -1;
    std::chrono::steady_clock::time_point last_{}, started_{};
};

struct SolveOptions {
    std::string scene, mesher, form_factors, solver, out = "radiosity-out", effects = "auto";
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
    auto scene = std::make_shared<Scene>(loadScene(options.scene));
    const auto mesher = chooseKernel<Mesher>(pick(options.mesher, scene->pipeline.mesher, "uniform"),
                                             options.mesher.empty() ? scene->pipeline.where(scene->path, "mesher") : "--mesher");
    const auto form_factors = chooseKernel<FormFactorKernel>(
        pick(options.form_factors, scene->pipeline.form_factors, "auto"),
        options.form_factors.empty() ? scene->pipeline.where(scene->path, "form_factors") : "--form-factors");
    const auto solver = chooseKernel<Solver>(pick(options.solver, scene->pipeline.solver, "southwell"),
                                             options.solver.empty() ? scene->pipeline.where(scene->path, "solver") : "--solver");

    StagingFolder folder(options.out, options.force);

    std::vector<std::string> warnings = scene->warnings;
    for (const std::string& w : scene->warnings)
        if (!options.quiet) std::cerr << "warning: " << w << '\n';
    ProgressLine progress(options.quiet);
    RunContext context;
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

    const Mesh& mesh = driver.mesh();

    // Every snapshot the driver publishes becomes snapshots/iteration_NNNNNN.vtp.
    std::vector<std::pair<double, std::string>> series;
    driver.addObserver([&](const std::shared_ptr<const Snapshot>& snapshot) {
        char name[64];
        std::snprintf(name, sizeof name, "snapshots/iteration_%06ld.vtp", snapshot->iteration);
        if (!series.empty() && series.back().second == name) return;
        writeVtp(folder.path() / name, mesh, *snapshot);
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
    FormFactorMatrix& matrix = driver.formFactors();
    writeElementsCsv(folder.path() / "elements.csv", mesh, final_snapshot->radiosity);
    writeConvergenceCsv(folder.path() / "convergence.csv", driver.convergence());
    // No form factors at all when the analysis showed B = E (nothing emits or reflects).
    const Effects& effects = driver.effects();
    const bool needs_matrix = effects.emitters.simulated && effects.interreflection.simulated;
    const bool write_matrix = needs_matrix && (options.write_form_factors || mesh.size() <= kFormFactorFileLimit);
    if (write_matrix) writeMatrixMarket(folder.path() / "form_factors.mtx", matrix);
    writeVtp(folder.path() / "solution.vtp", mesh, *final_snapshot);
    writePvd(folder.path() / "snapshots.pvd", series);

    nlohmann::json run;
    run["schema_version"] = 1;
    run["scene"] = {{"name", scene->name}, {"path", scene->path}};
    run["kernels"] = {{"mesher", kernelJson(driver.mesher())},
                      {"form_factors", kernelJson(driver.formFactorKernel())},
                      {"solver", kernelJson(driver.solver())}};
    run["effects"] = effects.toJson();
    run["seed"] = options.seed;
    run["threads"] = options.threads;
    run["elements"] = mesh.size();
    run["times_s"] = {{"mesh", driver.times().mesh_s},
                      {"form_factors", driver.times().form_factors_s},
                      {"solve", driver.times().solve_s}};
    run["form_factor_rows_computed"] = matrix.rowsComputed();
    run["form_factor_statistics"] = matrix.kernel().statistics();
    run["iterations"] = summary.iterations;
    run["converged"] = summary.converged;
    run["tolerance"] = summary.tolerance;
    run["residual"] = summary.residual;
    run["peak_memory_bytes"] = peakMemoryBytes();
    run["files"] = {"elements.csv", "convergence.csv", "solution.vtp", "snapshots.pvd"};
    if (write_matrix) run["files"].push_back("form_factors.mtx");
    run["snapshots"] = series.size();
    run["warnings"] = warnings;
    auto out = openForWriting(folder.path() / "run.json");
    out << run.dump(2) << '\n';
    out.close();
    if (!out) throw UserError((folder.path() / "run.json").string() + ": write failed");
    folder.commit();
    if (!options.quiet)
        std::cerr << mesh.size() << " elements: " << (summary.converged ? "converged" : "stopped") << " after "
                  << summary.iterations
                  << " iterations, residual " << summary.residual << "; wrote " << options.out << '\n';
    return 0;
}

template <class Interface>
void printStage(const char* title) {
    std::cout << title << " (reference: " << Interface::kReference << ")\n";
    for (const auto& [name, entry] : registry<Interface>().entries()) {
        std::cout << "  " << name << (name == Interface::kReference ? " [reference]" : "") << "  - " << entry.summary
                  << '\n';
        for (const ParamSpec& p : entry.params)
            std::cout << "      " << p.name << " (" << typeName(p.type) << ", default " << toString(p.default_value)
                      << ", " << describeRange(p) << "): " << p.doc << '\n';
    }
}

int listKernels() {
    printStage<Mesher>("meshers (--mesher)");
    printStage<FormFactorKernel>("form factors (--form-factors)");
    printStage<Solver>("solvers (--solver)");
    std::cout << "Select a kernel as NAME or NAME:key=value,key=value.\n";
    return 0;
}

int info(const std::string& path, const std::string& mesher_spec) {
    const Scene scene = loadScene(path);
    std::cout << "scene " << scene.name << " (" << scene.path << ")\n";
    if (!scene.description.empty()) std::cout << scene.description << "\n";
    std::vector<double> area(scene.surfaces.size(), 0.0);
    std::vector<int> count(scene.surfaces.size(), 0);
    for (const InputPolygon& p : scene.polygons) {
        area[std::size_t(p.surface)] += polygonArea(p.vertices);
        ++count[std::size_t(p.surface)];
    }
    double total = 0, emitted = 0;
    std::printf("%-20s %8s %12s  %-24s %-24s\n", "surface", "polygons", "area", "reflectance", "emitted radiosity");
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
    std::printf("%zu surfaces, %zu polygons, total area %.6g, emitted power %.6g W (sum over channels)\n",
                scene.surfaces.size(), scene.polygons.size(), total, emitted);
    std::size_t emitters = 0;
    for (const Surface& s : scene.surfaces) emitters += s.emitted_radiosity != Rgb(0.0);
    std::printf("emitters: %zu\n", emitters);
    auto scene_ptr = std::make_shared<Scene>(scene);
    Driver driver(scene_ptr, {}, {});
    driver.setMesher(chooseKernel<Mesher>(pick(mesher_spec, scene.pipeline.mesher, "uniform"),
                                          mesher_spec.empty() ? scene.pipeline.where(scene.path, "mesher") : "--mesher"));
    std::printf("elements with %s: %zu\n", driver.mesher().spec().c_str(), driver.mesh().size());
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

int main(int argc, char** argv) {
    CLI::App app{"radiosity: classical radiosity, step by step (mesh, form factors, solve)"};
    app.require_subcommand(1);
    SolveOptions options;
    auto* solve_cmd = app.add_subcommand("solve", "solve a scene and write the results into a folder");
    solve_cmd->add_option("scene", options.scene, "scene file (.obj or .json)")->required();
    solve_cmd->add_option("--mesher", options.mesher, "mesher NAME[:key=value,...] (see `radiosity kernels`)");
    solve_cmd->add_option("--form-factors", options.form_factors, "form-factor kernel NAME[:key=value,...]");
    solve_cmd->add_option("--solver", options.solver, "solver NAME[:key=value,...]");
    solve_cmd->add_option("--out", options.out, "output folder (default radiosity-out)");
    solve_cmd->add_option("--snapshot-every", options.snapshot_every,
                          "write a snapshot every K iterations (default 0: iterations 0, 1, 2, 4, 8, ... and the last)")
        ->check(CLI::NonNegativeNumber);
    solve_cmd->add_option("--seed", options.seed, "seed of the random kernels");
    solve_cmd->add_option("--threads", options.threads, "threads (default: every core)")->check(CLI::Range(0, 1024));
    solve_cmd->add_option("--effects", options.effects,
                          "auto: simulate only what the scene needs (default); all: force the full computation")
        ->check(CLI::IsMember({"auto", "all"}));
    solve_cmd->add_flag("--force", options.force, "replace an existing output folder");
    solve_cmd->add_flag("--quiet", options.quiet, "no progress or warnings on stderr");
    solve_cmd->add_flag("--write-form-factors", options.write_form_factors,
                        "write form_factors.mtx also for more than 2048 elements");
    solve_cmd->add_option("--memory-budget", options.memory_budget_gb,
                          "memory budget for the form-factor matrix, GB (default: half the physical memory)")
        ->check(CLI::PositiveNumber);
    app.add_subcommand("kernels", "list every kernel with its parameters");
    std::string info_scene, info_mesher;
    auto* info_cmd = app.add_subcommand("info", "surfaces, elements, areas, emitters, materials, warnings");
    info_cmd->add_option("scene", info_scene, "scene file")->required();
    info_cmd->add_option("--mesher", info_mesher, "mesher to count elements with");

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
        if (app.got_subcommand("kernels")) return listKernels();
        if (*info_cmd) return info(info_scene, info_mesher);
    } catch (const UserError& e) {
        std::cerr << "radiosity: " << e.what() << '\n';
        return 2;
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
