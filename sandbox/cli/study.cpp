// `radiosity study` (cli/study.h): each configuration a `radiosity solve` process, timed
// from outside; the rows into study.csv, the figures and study.md from the rows.
#include "cli/study.h"

#include "cli/interrupt.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <signal.h>
#include <sys/syscall.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/display.h"
#include "core/driver.h"
#include "core/errors.h"
#include "figures/chart.h"
#include "io/output.h"
#include "accuracy/reference.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace rad::cli {

namespace {

using Row = std::map<std::string, std::string>;  // column -> value

struct Configuration {
    std::string block;
    std::string mesher, form_factors, solver;  // full specs (every parameter)
    std::uint64_t seed = 1;
    std::string display;  // full spec of the display the probes are read through; "" for the solve's Gouraud
    std::string key() const { return keyOf(mesher, form_factors, solver, std::to_string(seed), display); }
    // The same key from a study.csv row (rows written before the display column have none: Gouraud).
    static std::string keyOf(const std::string& mesher, const std::string& form_factors, const std::string& solver,
                             const std::string& seed, const std::string& display) {
        return mesher + " | " + form_factors + " | " + solver + " | " + seed + (display.empty() ? "" : " | " + display);
    }
};

// A block of the study file: every combination of its meshers, form factors, solvers and displays.
struct Block {
    std::string name;
    std::vector<std::string> meshers, form_factors, solvers, displays;  // displays: {""} for Gouraud
    std::string where;  // for messages
};

struct Study {
    fs::path file;  // empty for a quick grid
    std::string description;
    std::string scene;  // as the runs get it
    std::string scene_hash;  // hashScene() of it: a study.csv row says which version of the scene it measured
    int seeds = 1, threads = 0;
    double budget_s = 600;
    std::vector<double> targets{0.1, 0.03, 0.01, 0.003};
    std::vector<Configuration> configurations;
    std::vector<std::string> parameter_columns;  // "mesher.max_edge", ...
};

// The line of the first occurrence of "key" in the text (for messages about a key).
int lineOfKey(const std::string& text, const std::string& key) {
    const std::size_t at = text.find("\"" + key + "\"");
    if (at == std::string::npos) return 0;
    return 1 + int(std::count(text.begin(), text.begin() + long(at), '\n'));
}

template <class Interface>
StageChoice<Interface> checkSpec(const std::string& spec, const std::string& where) {
    return chooseKernel<Interface>(spec, where);
}

template <class Choice>  // a StageChoice or a DisplayChoice
void addColumns(const Choice& choice, const std::string& stage, std::vector<std::string>& columns) {
    for (const auto& entry : choice.params.values()) {
        const std::string column = stage + "." + entry.first;
        if (std::find(columns.begin(), columns.end(), column) == columns.end()) columns.push_back(column);
    }
}

// The display's full spec, its parameters added to the columns ("" stays "": Gouraud, the solve's own).
std::string displaySpec(const std::string& spec, const std::string& where, std::vector<std::string>& columns) {
    if (spec.empty()) return spec;
    const DisplayChoice display = chooseDisplay(spec, where);
    std::string full = display.entry->name;
    bool first = true;
    for (const auto& entry : display.params.values()) {
        full += (first ? ":" : ",") + entry.first + "=" + toString(entry.second);
        first = false;
    }
    addColumns(display, "display", columns);
    return full;
}

Study expand(Study study, const std::vector<Block>& blocks) {
    std::set<std::string> seen;
    for (const Block& block : blocks) {
        for (const std::string& m : block.meshers) {
            const auto mesher = checkSpec<Mesher>(m, block.where + ": mesher");
            addColumns(mesher, "mesher", study.parameter_columns);
            for (const std::string& f : block.form_factors) {
                const auto ff = checkSpec<FormFactorKernel>(f, block.where + ": form_factors");
                addColumns(ff, "form_factors", study.parameter_columns);
                const bool random = ff.params.values().count("seed") > 0;
                for (const std::string& s : block.solvers) {
                    const auto solver = checkSpec<Solver>(s, block.where + ": solver");
                    addColumns(solver, "solver", study.parameter_columns);
                    for (const std::string& d : block.displays) {
                        const std::string display = displaySpec(d, block.where + ": display", study.parameter_columns);
                        const bool random_display = !display.empty() && display.rfind("final_gather", 0) == 0;
                        for (int k = 1; k <= (random || random_display ? study.seeds : 1); ++k) {
                            Configuration c{block.name, mesher.spec(), ff.spec(), solver.spec(), std::uint64_t(k), display};
                            if (seen.insert(c.key()).second) study.configurations.push_back(c);
                        }
                    }
                }
            }
        }
    }
    std::sort(study.parameter_columns.begin(), study.parameter_columns.end());
    return study;
}

Study readStudy(const StudyOptions& options) {
    Study study;
    std::vector<Block> blocks;
    if (options.study_file.empty()) {
        if (options.scene.empty())
            throw UserError("radiosity study: give a STUDY.json file, or --scene with --mesher/--form-factors/--solver");
        study.scene = options.scene;
        auto or_default = [](const std::vector<std::string>& given, const char* fallback) {
            return given.empty() ? std::vector<std::string>{fallback} : given;
        };
        blocks.push_back({"grid", or_default(options.meshers, DefaultKernels::mesher),
                          or_default(options.form_factors, DefaultKernels::form_factors),
                          or_default(options.solvers, DefaultKernels::solver),
                          options.displays.empty() ? std::vector<std::string>{""} : options.displays, "--"});
    } else {
        study.file = options.study_file;
        std::ifstream in(study.file);
        if (!in || fs::is_directory(study.file)) throw UserError(study.file.string() + ": cannot read the study file");
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        nlohmann::ordered_json json;
        try {
            json = nlohmann::ordered_json::parse(text);
        } catch (const nlohmann::json::parse_error& e) {
            const std::string what = e.what();
            const std::size_t at = what.find("line ");
            int line = at == std::string::npos ? 0 : std::atoi(what.c_str() + at + 5);
            throw UserError(SourceLocation{study.file.string(), line}.str() + ": not valid JSON (" +
                            what.substr(what.find(':') == std::string::npos ? 0 : what.rfind(": ") + 2) + ")");
        }
        const std::string file = study.file.string();
        auto fail = [&](const std::string& key, const std::string& what) -> void {
            throw UserError(SourceLocation{file, lineOfKey(text, key)}.str() + ": " + what);
        };
        if (!json.is_object()) throw UserError(file + ":1: a study file is one JSON object {...}");
        const std::vector<std::string> valid{"description", "scene", "seeds", "threads", "budget_s", "targets", "blocks"};
        for (const auto& item : json.items())
            if (std::find(valid.begin(), valid.end(), item.key()) == valid.end())
                fail(item.key(), "unknown key \"" + item.key() +
                                     "\"; valid keys: description, scene, seeds, threads, budget_s, targets, blocks");
        if (!json.contains("scene") || !json["scene"].is_string()) fail("scene", "\"scene\" (a string: the scene file) is required");
        if (!json.contains("blocks") || !json["blocks"].is_array() || json["blocks"].empty())
            fail("blocks", "\"blocks\" (a non-empty array of {mesher, form_factors, solver}) is required");
        study.description = json.value("description", "");
        const fs::path scene = json["scene"].get<std::string>();
        study.scene = (scene.is_absolute() ? scene : study.file.parent_path() / scene).lexically_normal().string();
        auto integer = [&](const char* key, int low, int high, int fallback) {
            if (!json.contains(key)) return fallback;
            if (!json[key].is_number_integer() || json[key].get<long>() < low || json[key].get<long>() > high)
                fail(key, std::string("\"") + key + "\" must be an integer in [" + std::to_string(low) + ", " +
                              std::to_string(high) + "]");
            return json[key].get<int>();
        };
        study.seeds = integer("seeds", 1, 1000, 1);
        study.threads = integer("threads", 0, 1024, 0);
        if (json.contains("budget_s")) {
            if (!json["budget_s"].is_number() || !(json["budget_s"].get<double>() > 0))
                fail("budget_s", "\"budget_s\" must be a positive number of seconds");
            study.budget_s = json["budget_s"].get<double>();
        }
        if (json.contains("targets")) {
            study.targets.clear();
            if (!json["targets"].is_array()) fail("targets", "\"targets\" must be an array of relative errors, e.g. [0.1, 0.01]");
            for (const auto& t : json["targets"]) {
                if (!t.is_number() || !(t.get<double>() > 0 && t.get<double>() < 10))
                    fail("targets", "\"targets\" must be relative errors in (0, 10), e.g. 0.01 for 1%");
                study.targets.push_back(t.get<double>());
            }
        }
        int index = 0;
        for (const auto& block : json["blocks"]) {
            const std::string where = SourceLocation{file, lineOfKey(text, "blocks")}.str() + ": blocks[" +
                                      std::to_string(index) + "]";
            if (!block.is_object()) throw UserError(where + ": must be an object {mesher, form_factors, solver}");
            for (const auto& item : block.items())
                if (item.key() != "name" && item.key() != "mesher" && item.key() != "form_factors" &&
                    item.key() != "solver" && item.key() != "display")
                    fail(item.key(), "unknown key \"" + item.key() +
                                         "\" in a block; valid keys: name, mesher, form_factors, solver, display");
            auto list = [&](const char* key, const char* fallback) {
                std::vector<std::string> out;
                if (!block.contains(key)) return std::vector<std::string>{fallback};
                const auto& value = block[key];
                if (value.is_string()) return std::vector<std::string>{value.get<std::string>()};
                if (!value.is_array() || value.empty()) throw UserError(where + ": \"" + key + "\" must be a SPEC or a non-empty array of SPECs");
                for (const auto& v : value) {
                    if (!v.is_string()) throw UserError(where + ": \"" + key + "\" entries must be strings \"NAME:key=value,...\"");
                    out.push_back(v.get<std::string>());
                }
                return out;
            };
            blocks.push_back({block.value("name", "block " + std::to_string(index)), list("mesher", DefaultKernels::mesher),
                              list("form_factors", DefaultKernels::form_factors), list("solver", DefaultKernels::solver),
                              list("display", ""), where});
            ++index;
        }
    }
    if (options.seeds > 0) study.seeds = options.seeds;
    if (options.threads >= 0) study.threads = options.threads;
    if (options.budget_s > 0) study.budget_s = options.budget_s;
    if (!fs::is_regular_file(study.scene)) throw UserError(study.scene + ": no such scene file (the study's \"scene\")");
    study.scene_hash = hashScene(loadScene(study.scene));
    return expand(std::move(study), blocks);
}

// ---- CSV -----------------------------------------------------------------------------------

// A study.csv written before faces has no "worst" columns: its worst surface stands in.
std::vector<Row> readCsv(const fs::path& file) {
    std::vector<Row> rows = readCsvRows(file);
    for (Row& row : rows)
        if (!row.count("worst") && row.count("surface_max")) {
            row["worst"] = row["surface_max"];
            row["worst_name"] = row.count("worst_surface") ? row["worst_surface"] : "";
            row["noise_worst"] = row.count("noise_surface_max") ? row["noise_surface_max"] : "";
        }
    return rows;
}

const std::vector<std::string> kLeadingColumns{"block", "status", "method", "mesher", "form_factors", "solver", "seed",
                                                "display", "scene", "scene_hash"};
const std::vector<std::string> kResultColumns{
    "elements", "wall_s", "cpu_s", "peak_memory_mb", "mesh_s", "form_factors_s", "solve_s", "display_s", "output_s",
    "form_factor_rows", "iterations", "converged", "residual", "tolerance",
    "worst", "worst_name", "face_max", "worst_face", "face_mean", "noise_worst",
    "surface_max", "worst_surface", "surface_mean", "probe_l1", "probe_linf", "probe_flat_l1", "probe_flat_linf",
    "noise_surface_max", "noise_probe_l1", "message"};

void writeCsv(const fs::path& file, const std::vector<std::string>& columns, const std::vector<Row>& rows) {
    const fs::path partial = file.string() + ".partial";
    {
        auto out = openForWriting(partial);
        for (std::size_t k = 0; k < columns.size(); ++k) out << (k ? "," : "") << csvField(columns[k]);
        out << '\n';
        for (const Row& row : rows) {
            for (std::size_t k = 0; k < columns.size(); ++k) {
                const auto found = row.find(columns[k]);
                out << (k ? "," : "") << (found == row.end() ? "" : csvField(found->second));
            }
            out << '\n';
        }
        out.flush();
        if (!out) throw UserError(partial.string() + ": write failed");
    }
    fs::rename(partial, file);
}

std::string text(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.6g", v);
    return buffer;
}

// "uniform + hemicube + southwell", "discontinuity + montecarlo pairs + gauss_seidel",
// "uniform + stochastic_jacobi" (a solver that stores no F names no form-factor kernel): the
// series a run belongs to, named by every kernel its runs used.
std::string methodOf(const Configuration& c) {
    const auto mesher = chooseKernel<Mesher>(c.mesher, "study");
    const auto ff = chooseKernel<FormFactorKernel>(c.form_factors, "study");
    const auto solver = chooseKernel<Solver>(c.solver, "study");
    std::string name = mesher.entry->name + " + ";
    if (solver.entry->traits.form_factors != FormFactorAccess::None) {
        name += ff.entry->name;
        if (ff.params.values().count("strategy")) name += " " + ff.params.word("strategy");
        name += " + ";
    }
    name += solver.entry->name;
    if (!c.display.empty()) name += " + " + chooseDisplay(c.display, "study").entry->name;
    return name;
}

// ---- Running one configuration ----------------------------------------------------------------

struct Outcome {
    bool finished = false, timed_out = false, interrupted = false;
    int exit_status = -1;
    double wall_s = 0, cpu_s = 0, peak_mb = 0;
};

Outcome runProcess(const std::vector<std::string>& args, const fs::path& log, double budget_s) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    // posix_spawn, not fork: glibc starts the child with vfork semantics, so the study's own
    // address space is not copied first (a fork of this process took part of each run's wall
    // time: some milliseconds of a 40 ms run). The child gets its own process group (so a stop
    // kills what it started) and the log as stdout and stderr.
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attributes, 0);
    pid_t child = -1;
    const auto start = std::chrono::steady_clock::now();
    const int spawned = posix_spawn(&child, argv[0], &files, &attributes, argv.data(), environ);
    posix_spawn_file_actions_destroy(&files);
    posix_spawnattr_destroy(&attributes);
    if (spawned != 0) throw UserError("radiosity study: cannot start " + args[0] + " (" + std::strerror(spawned) + ")");
    Outcome outcome;
    int status = 0;
    rusage usage{};
    // Woken the moment the child exits (poll on its pidfd), so that wall_s is the run's own time
    // and not rounded up to a polling period; every 50 ms the interrupt and the budget are checked.
    const int exited = int(syscall(SYS_pidfd_open, child, 0));  // glibc 2.36's <sys/pidfd.h> lacks extern "C"
    while (true) {
        if (exited >= 0) {
            pollfd waiting{exited, POLLIN, 0};
            poll(&waiting, 1, 50);
        } else {
            std::this_thread::sleep_for(std::chrono::milliseconds(1));  // no pidfd (kernel < 5.3)
        }
        const pid_t done = wait4(child, &status, WNOHANG, &usage);
        if (done == child) break;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (interruptToken().cancelled() && !outcome.timed_out) {  // Ctrl-C: stop the run, then the study
            kill(-child, SIGKILL);
            kill(child, SIGKILL);
            outcome.interrupted = outcome.timed_out = true;
        }
        if (elapsed > budget_s && !outcome.timed_out) {
            kill(-child, SIGKILL);
            kill(child, SIGKILL);
            outcome.timed_out = true;
        }
    }
    outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (exited >= 0) close(exited);
    outcome.cpu_s = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                    1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    outcome.peak_mb = double(usage.ru_maxrss) * 1024.0 / 1e6;  // ru_maxrss: kilobytes
    outcome.finished = WIFEXITED(status);
    outcome.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return outcome;
}

std::string lastLine(const fs::path& file) {
    std::ifstream in(file);
    std::string line, last;
    while (std::getline(in, line))
        if (!line.empty()) last = line;
    return last;
}

Row runConfiguration(const Study& study, const Configuration& c, const fs::path& work, const char* self) {
    Row row;
    row["block"] = c.block;
    row["method"] = methodOf(c);
    row["mesher"] = c.mesher;
    row["form_factors"] = c.form_factors;
    row["solver"] = c.solver;
    row["seed"] = std::to_string(c.seed);
    row["display"] = c.display;
    if (!c.display.empty()) {
        const DisplayChoice display = chooseDisplay(c.display, "study");
        for (const auto& entry : display.params.values()) row["display." + entry.first] = toString(entry.second);
    }
    row["scene"] = study.scene;
    row["scene_hash"] = study.scene_hash;
    for (const auto& [stage, spec] : {std::pair{"mesher", c.mesher}, std::pair{"form_factors", c.form_factors},
                                      std::pair{"solver", c.solver}}) {
        Params params;
        if (std::string(stage) == "mesher") params = chooseKernel<Mesher>(spec, "study").params;
        else if (std::string(stage) == "form_factors") params = chooseKernel<FormFactorKernel>(spec, "study").params;
        else params = chooseKernel<Solver>(spec, "study").params;
        for (const auto& entry : params.values()) row[std::string(stage) + "." + entry.first] = toString(entry.second);
    }
    const fs::path out = work / "run";
    std::error_code ignored;
    fs::remove_all(out, ignored);
    const fs::path log = work / "run.log";
    std::vector<std::string> args{self, "solve", study.scene, "--mesher", c.mesher, "--form-factors",
                                  c.form_factors, "--solver", c.solver, "--seed", std::to_string(c.seed),
                                  "--threads", std::to_string(study.threads), "--out", out.string(),
                                  "--force", "--quiet"};
    if (!c.display.empty()) args.insert(args.end(), {"--display", c.display});
    const Outcome outcome = runProcess(args, log, study.budget_s);
    if (outcome.interrupted) throw Cancelled();  // the runs so far are in study.csv: it resumes there
    row["wall_s"] = text(outcome.wall_s);
    row["cpu_s"] = text(outcome.cpu_s);
    row["peak_memory_mb"] = text(outcome.peak_mb);
    if (outcome.timed_out) {
        row["status"] = "timeout";
        row["message"] = "stopped after the budget of " + text(study.budget_s) + " s";
    } else if (!outcome.finished || outcome.exit_status != 0) {
        row["status"] = "failed";
        const std::string line = lastLine(log);
        row["message"] = line.empty() ? "exit status " + std::to_string(outcome.exit_status) : line;
    } else {
        try {
            std::ifstream in(out / "run.json");
            const nlohmann::json run = nlohmann::json::parse(in);
            row["status"] = "ok";
            row["elements"] = std::to_string(run.at("elements").get<long>());
            for (const char* stage : {"mesh", "form_factors", "solve", "display", "output"})
                row[std::string(stage) + "_s"] = text(run.at("times_s").value(stage, 0.0));
            row["form_factor_rows"] = std::to_string(run.value("form_factor_rows_computed", 0L));
            row["iterations"] = std::to_string(run.at("iterations").get<long>());
            row["converged"] = run.at("converged").get<bool>() ? "true" : "false";
            row["residual"] = text(run.at("residual").get<double>());
            row["tolerance"] = text(run.at("tolerance").get<double>());
            if (run.contains("error")) {
                const auto& e = run["error"];
                // "worst": the worst face where the reference has faces, else the worst surface.
                const bool faces = e.value("faces_measured", false);
                row["worst"] = text(e.at(faces ? "face_max" : "surface_max").get<double>());
                row["worst_name"] = e.at(faces ? "worst_face" : "worst_surface").get<std::string>();
                if (faces) {
                    row["face_max"] = text(e.at("face_max").get<double>());
                    row["worst_face"] = e.at("worst_face").get<std::string>();
                    row["face_mean"] = text(e.at("face_mean").get<double>());
                }
                row["noise_worst"] = text(faces ? e.at("reference_noise").value("face_max", 0.0)
                                                : e.at("reference_noise").at("surface_max").get<double>());
                row["surface_max"] = text(e.at("surface_max").get<double>());
                row["worst_surface"] = e.at("worst_surface").get<std::string>();
                row["surface_mean"] = text(e.at("surface_mean").get<double>());
                row["probe_l1"] = text(e.at("probe_smooth_l1").get<double>());
                row["probe_linf"] = text(e.at("probe_smooth_linf").get<double>());
                row["probe_flat_l1"] = text(e.at("probe_flat_l1").get<double>());
                row["probe_flat_linf"] = text(e.at("probe_flat_linf").get<double>());
                row["noise_surface_max"] = text(e.at("reference_noise").at("surface_max").get<double>());
                row["noise_probe_l1"] = text(e.at("reference_noise").at("probe_l1").get<double>());
            } else {
                row["message"] = "no reference: no error measured";
            }
        } catch (const std::exception& e) {
            row["status"] = "failed";
            row["message"] = std::string("unreadable run.json: ") + e.what();
        }
    }
    fs::remove_all(out, ignored);
    fs::remove(log, ignored);
    return row;
}

// ---- Figures and the report -------------------------------------------------------------------

double number(const Row& row, const std::string& column) {
    const auto found = row.find(column);
    if (found == row.end() || found->second.empty()) return std::nan("");
    char* end = nullptr;
    const double v = std::strtod(found->second.c_str(), &end);
    return end && *end == '\0' ? v : std::nan("");
}

bool usable(const Row& row, const std::string& error_column) {
    return row.count("status") && row.at("status") == "ok" && std::isfinite(number(row, error_column)) &&
           std::isfinite(number(row, "wall_s"));
}

// Indices of the rows on the Pareto front of (wall_s, error): no other run is both faster and more accurate.
std::vector<std::size_t> paretoFront(const std::vector<Row>& rows, const std::string& error_column) {
    std::vector<std::size_t> order;
    for (std::size_t k = 0; k < rows.size(); ++k)
        if (usable(rows[k], error_column)) order.push_back(k);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const double ta = number(rows[a], "wall_s"), tb = number(rows[b], "wall_s");
        return ta != tb ? ta < tb : number(rows[a], error_column) < number(rows[b], error_column);
    });
    std::vector<std::size_t> front;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k : order) {
        const double e = number(rows[k], error_column);
        if (e < best) {
            front.push_back(k);
            best = e;
        }
    }
    return front;
}

std::vector<std::string> methodsOf(const std::vector<Row>& rows) {
    std::vector<std::string> methods;
    for (const Row& row : rows) {
        const auto found = row.find("method");
        if (found != row.end() && std::find(methods.begin(), methods.end(), found->second) == methods.end())
            methods.push_back(found->second);
    }
    return methods;
}

double noiseOf(const std::vector<Row>& rows, const std::string& column) {
    double noise = 0.0;
    for (const Row& row : rows)
        if (std::isfinite(number(row, column))) noise = std::max(noise, number(row, column));
    return noise;
}

void paretoChart(const fs::path& file, const std::vector<Row>& rows, const std::string& error_column,
                 const std::string& error_label, const std::string& noise_column, const std::string& scene,
                 const std::vector<double>& targets) {
    fig::Chart chart;
    chart.title = "What accuracy costs in time: " + scene;
    chart.x_label = "total time of radiosity solve (s, wall clock)";
    chart.y_label = error_label + " (%)";
    chart.log_x = chart.log_y = true;
    const std::vector<std::string> methods = methodsOf(rows);
    for (std::size_t m = 0; m < methods.size(); ++m) {
        fig::Series series;
        series.label = methods[m];
        series.colour = fig::paletteColour(m);
        for (const Row& row : rows)
            if (row.at("method") == methods[m] && usable(row, error_column)) {
                series.x.push_back(number(row, "wall_s"));
                series.y.push_back(100.0 * number(row, error_column));
            }
        chart.series.push_back(series);
    }
    fig::Series front;
    front.label = "Pareto front";
    front.colour = {40, 40, 40};
    front.markers = false;
    front.line = true;
    // A staircase: each front point's error holds until the next, faster-to-better point.
    for (std::size_t k : paretoFront(rows, error_column)) {
        const double t = number(rows[k], "wall_s"), e = 100.0 * number(rows[k], error_column);
        if (!front.x.empty()) {
            front.x.push_back(t);
            front.y.push_back(front.y.back());
        }
        front.x.push_back(t);
        front.y.push_back(e);
    }
    chart.series.push_back(front);
    for (double t : targets) chart.guides.push_back({100.0 * t, text(100.0 * t) + "%"});
    const double noise = noiseOf(rows, noise_column);
    if (noise > 0) chart.guides.push_back({200.0 * noise, "2x reference noise"});
    // Room below the plot for a legend of many series (every method of a study: three to a row).
    chart.height += 28 * static_cast<int>((chart.series.size() + 2) / 3);
    fig::writeChartPng(file, chart);
}

// What the "worst" column measures: the worst face when every measured row has faces.
std::string worstLabel(const std::vector<Row>& rows) {
    bool faces = false, surfaces = false;
    for (const Row& row : rows)
        if (usable(row, "worst")) (row.count("face_max") && !row.at("face_max").empty() ? faces : surfaces) = true;
    return faces && !surfaces ? "worst face error" : "worst surface error";
}

void elementsChart(const fs::path& file, const std::vector<Row>& rows, const std::string& scene) {
    fig::Chart chart;
    chart.title = "Error against mesh size: " + scene;
    chart.x_label = "elements";
    chart.y_label = worstLabel(rows) + " (%)";
    chart.log_x = chart.log_y = true;
    const std::vector<std::string> methods = methodsOf(rows);
    for (std::size_t m = 0; m < methods.size(); ++m) {
        // For each mesh size, the best run of the method (its most accurate setting).
        std::map<double, double> best;
        for (const Row& row : rows)
            if (row.at("method") == methods[m] && usable(row, "worst")) {
                const double n = number(row, "elements"), e = 100.0 * number(row, "worst");
                if (!best.count(n) || e < best[n]) best[n] = e;
            }
        fig::Series series;
        series.label = methods[m] + " (best setting per mesh)";
        series.colour = fig::paletteColour(m);
        series.line = true;
        for (const auto& [n, e] : best) series.x.push_back(n), series.y.push_back(e);
        chart.series.push_back(series);
    }
    const double noise = noiseOf(rows, "noise_worst");
    if (noise > 0) chart.guides.push_back({200.0 * noise, "2x reference noise"});
    // Room below the plot for a legend of many series (every method of a study: three to a row).
    chart.height += 28 * static_cast<int>((chart.series.size() + 2) / 3);
    fig::writeChartPng(file, chart);
}

std::string percent(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, v >= 0.01 ? "%.1f%%" : v >= 1e-4 ? "%.2f%%" : "%.2g%%", 100.0 * v);
    return buffer;
}

// The configuration as a user would type it: the parameters not at their defaults, and those
// the study varies (so that every row of a table names its mesh size and resolution). Choice:
// a StageChoice or a DisplayChoice (an entry and its parameters).
template <class Choice>
std::string choiceText(const Choice& choice, const std::string& stage, const std::set<std::string>& varying) {
    std::string out = choice.entry->name;
    bool first = true;
    for (const ParamSpec& p : choice.entry->params) {
        const bool shown = choice.params.value(p.name) != p.default_value || varying.count(stage + "." + p.name);
        if (!shown || p.name == "seed") continue;
        out += (first ? ":" : ",") + p.name + "=" + toString(choice.params.value(p.name));
        first = false;
    }
    return out;
}
template <class Interface>
std::string specText(const std::string& full, const std::string& stage, const std::set<std::string>& varying) {
    return choiceText(chooseKernel<Interface>(full, "study"), stage, varying);
}
std::string displayText(const std::string& full, const std::set<std::string>& varying) {
    return choiceText(chooseDisplay(full, "study"), "display", varying);
}

std::string configurationText(const Row& row, const std::set<std::string>& varying) {
    const bool own_form_factors =  // a solver that stores no F: the form-factor kernel is not used
        chooseKernel<Solver>(row.at("solver"), "study").entry->traits.form_factors == FormFactorAccess::None;
    return "`" + specText<Mesher>(row.at("mesher"), "mesher", varying) + "` `" +
           (own_form_factors ? "" : specText<FormFactorKernel>(row.at("form_factors"), "form_factors", varying) + "` `") +
           specText<Solver>(row.at("solver"), "solver", varying) + "`" +
           (row.count("display") && !row.at("display").empty() ? " `" + displayText(row.at("display"), varying) + "`" : "") +
           (row.at("seed") != "1" ? " seed " + row.at("seed") : "");
}

// Parameter columns that take more than one value among the rows.
std::set<std::string> varyingColumns(const std::vector<Row>& rows) {
    std::map<std::string, std::set<std::string>> values;
    for (const Row& row : rows)
        for (const auto& [column, value] : row)
            if (column.find('.') != std::string::npos && !value.empty()) values[column].insert(value);
    std::set<std::string> out;
    for (const auto& [column, seen] : values)
        if (seen.size() > 1) out.insert(column);
    return out;
}

std::string seconds(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, v < 10 ? "%.3g" : "%.1f", v);
    return buffer;
}

void writeReport(const fs::path& file, const Study& study, const std::vector<Row>& rows) {
    const std::set<std::string> varying = varyingColumns(rows);
    std::ostringstream md;
    const std::string scene = fs::path(study.scene).stem().string();
    md << "# Study: " << scene << "\n\n";
    if (!study.description.empty()) md << study.description << "\n\n";
    std::size_t ok = 0, failed = 0;
    for (const Row& row : rows) (row.at("status") == "ok" ? ok : failed)++;
    md << ok << " runs measured, " << failed << " failed or stopped (their rows in `study.csv` say why). "
       << "Each run is a separate `radiosity solve` process, timed from outside (wall clock, whole process: "
          "meshing, form factors, solve, writing the outputs). Errors are against the scene's reference "
          "(`reference.json`): the worst face error is the largest relative error of a face's mean radiosity "
          "over all faces and channels (a face: a surface's connected set of coplanar polygons, so a block has "
          "five; a reference made before faces gives the worst surface instead), and names the face; the probe error is the area-weighted mean relative error at "
          "the reference's probe points, the solution read through Gouraud display (or through the display "
          "kernel a run's `display` column names, e.g. final gathering, whose time is in the run's).\n\n";
    const double noise_surface = noiseOf(rows, "noise_worst"), noise_probe = noiseOf(rows, "noise_probe_l1");
    md << "The reference's own noise: " << percent(noise_surface) << " per face (worst), " << percent(noise_probe)
       << " per probe (mean); errors below twice these cannot be told from zero.\n\n";
    const std::string worst_label = worstLabel(rows);
    md << "![Pareto front, " << worst_label << "](pareto.png)\n\n![Pareto front, mean probe error](pareto_probes.png)\n\n"
       << "![Error against elements](error_vs_elements.png)\n\n";
    for (const auto& [column, label, noise] :
         {std::tuple{std::string("worst"), worst_label, noise_surface},
          std::tuple{std::string("probe_l1"), std::string("mean probe error"), noise_probe}}) {
        md << "## Fastest configuration for each target (" << label << ")\n\n"
           << "| target | fastest run | time (s) | " << label << " | elements | peak memory (MB) |\n"
           << "|---|---|---|---|---|---|\n";
        for (double target : study.targets) {
            const Row* best = nullptr;
            for (const Row& row : rows)
                if (usable(row, column) && number(row, column) <= target &&
                    (!best || number(row, "wall_s") < number(*best, "wall_s")))
                    best = &row;
            md << "| " << percent(target) << (target < 2.0 * noise ? " (below 2x the reference's noise)" : "") << " | ";
            if (best)
                md << configurationText(*best, varying) << " | " << seconds(number(*best, "wall_s")) << " | "
                   << percent(number(*best, column)) << " | " << best->at("elements") << " | "
                   << std::lround(number(*best, "peak_memory_mb")) << " |\n";
            else
                md << "not reached | | | | |\n";
        }
        md << "\n## Pareto-optimal configurations (" << label << ")\n\n"
           << "No other run is both faster and more accurate.\n\n"
           << "| time (s) | " << label << " | method | configuration | elements | iterations |\n"
           << "|---|---|---|---|---|---|\n";
        for (std::size_t k : paretoFront(rows, column)) {
            const Row& row = rows[k];
            md << "| " << seconds(number(row, "wall_s")) << " | " << percent(number(row, column)) << " | " << row.at("method")
               << " | " << configurationText(row, varying) << " | " << row.at("elements") << " | " << row.at("iterations") << " |\n";
        }
        md << "\n";
    }
    md << "Reproduce: `build/bin/radiosity study " << (study.file.empty() ? "--scene " + study.scene : study.file.string())
       << "`.\n";
    auto out = openForWriting(file);
    out << md.str();
}

void writeOutputs(const fs::path& folder, const Study& study, const std::vector<Row>& rows) {
    const std::string scene = fs::path(study.scene).stem().string();
    paretoChart(folder / "pareto.png", rows, "worst", worstLabel(rows), "noise_worst", scene,
                study.targets);
    paretoChart(folder / "pareto_probes.png", rows, "probe_l1", "mean probe error", "noise_probe_l1", scene,
                study.targets);
    elementsChart(folder / "error_vs_elements.png", rows, scene);
    writeReport(folder / "study.md", study, rows);
}

std::string duration(double seconds) {
    char buffer[32];
    if (seconds < 60) std::snprintf(buffer, sizeof buffer, "%.0f s", seconds);
    else std::snprintf(buffer, sizeof buffer, "%dm%02ds", int(seconds) / 60, int(seconds) % 60);
    return buffer;
}

}  // namespace

void addStudyOptions(CLI::App& command, StudyOptions& options) {
    command.add_option("study", options.study_file, "study file (STUDY.json; see cli/study.h or the README)");
    command.add_option("--out", options.out, "output folder (default: the study file's name); reused to resume");
    command.add_option("--scene", options.scene, "quick grid: the scene (instead of a study file)");
    command.add_option("--mesher", options.meshers, "quick grid: a mesher SPEC (repeat for several)");
    command.add_option("--form-factors", options.form_factors, "quick grid: a form-factor SPEC (repeat for several)");
    command.add_option("--solver", options.solvers, "quick grid: a solver SPEC (repeat for several)");
    command.add_option("--display", options.displays,
                       "quick grid: a display SPEC the probes are read through (repeat for several; default Gouraud)");
    command.add_option("--seeds", options.seeds, "runs (seeds 1..N) of each configuration of a random kernel")
        ->check(CLI::Range(1, 1000));
    command.add_option("--threads", options.threads, "threads of each run (default: every core)")->check(CLI::Range(0, 1024));
    command.add_option("--budget", options.budget_s, "seconds a run may take before it is stopped (default 600)")
        ->check(CLI::PositiveNumber);
    command.add_flag("--fresh", options.fresh, "start again: forget the runs already in study.csv");
    command.add_flag("--figures-only", options.figures_only, "run nothing: redraw the figures and study.md from study.csv");
    command.add_flag("--quiet", options.quiet, "no progress lines");
}

int runStudy(const StudyOptions& options, const char* self) {
    const Study study = readStudy(options);
    fs::path folder = options.out;
    if (folder.empty()) folder = study.file.empty() ? fs::path("study-out") : fs::path(study.file.stem());
    if (fs::exists(folder) && !fs::is_directory(folder))
        throw UserError(folder.string() + ": exists and is not a folder (--out names a folder)");
    std::error_code error;
    fs::create_directories(folder, error);
    if (error) throw UserError(folder.string() + ": cannot create (" + error.message() + ")");
    const fs::path csv = folder / "study.csv";

    std::vector<std::string> columns = kLeadingColumns;
    columns.insert(columns.end(), study.parameter_columns.begin(), study.parameter_columns.end());
    columns.insert(columns.end(), kResultColumns.begin(), kResultColumns.end());

    // Resume: keep the rows of configurations of this study that are already there.
    std::map<std::string, Row> done;
    if (!options.fresh)
        for (const Row& row : readCsv(csv)) {
            if (!row.count("mesher") || !row.count("form_factors") || !row.count("solver") || !row.count("seed")) continue;
            done[Configuration::keyOf(row.at("mesher"), row.at("form_factors"), row.at("solver"), row.at("seed"),
                                      row.count("display") ? row.at("display") : "")] = row;
        }
    std::vector<Row> rows;
    std::vector<const Configuration*> pending;
    for (const Configuration& c : study.configurations) {
        const auto found = done.find(c.key());
        if (found != done.end()) rows.push_back(found->second);
        else pending.push_back(&c);
    }
    const std::string self_exe = fs::read_symlink("/proc/self/exe", error).string();
    const std::string program = error ? std::string(self) : self_exe;
    if (!options.quiet)
        std::printf("study of %s: %zu configurations, %zu already in %s, %zu to run\n", study.scene.c_str(),
                    study.configurations.size(), rows.size(), csv.string().c_str(), pending.size());
    std::size_t failed = 0;
    if (!options.figures_only) {
        const fs::path work = folder / ".work";
        fs::create_directories(work, error);
        const auto start = std::chrono::steady_clock::now();
        for (std::size_t k = 0; k < pending.size(); ++k) {
            const Configuration& c = *pending[k];
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            if (!options.quiet) {
                const std::string left = k == 0 ? "?" : duration(elapsed / double(k) * double(pending.size() - k));
                std::printf("[%zu/%zu] %s %s %s%s%s  (%s so far, about %s left)\n", k + 1, pending.size(),
                            chooseKernel<Mesher>(c.mesher, "study").shortSpec().c_str(),
                            chooseKernel<FormFactorKernel>(c.form_factors, "study").shortSpec().c_str(),
                            chooseKernel<Solver>(c.solver, "study").shortSpec().c_str(),
                            c.display.empty() ? "" : (" " + c.display).c_str(),
                            c.seed != 1 ? (" seed " + std::to_string(c.seed)).c_str() : "", duration(elapsed).c_str(),
                            left.c_str());
                std::fflush(stdout);
            }
            Row row = runConfiguration(study, c, work, program.c_str());
            if (row["status"] != "ok") {
                ++failed;
                if (!options.quiet) std::printf("    %s: %s\n", row["status"].c_str(), row["message"].c_str());
            } else if (!options.quiet) {
                std::printf("    %s elements, %s s, worst %s %s (%s), probes %s\n", row["elements"].c_str(),
                            row["wall_s"].c_str(), row["face_max"].empty() ? "surface" : "face",
                            row["worst"].empty() ? "-" : percent(number(row, "worst")).c_str(), row["worst_name"].c_str(),
                            row["probe_l1"].empty() ? "-" : percent(number(row, "probe_l1")).c_str());
            }
            rows.push_back(row);
            writeCsv(csv, columns, rows);  // after every run: an interrupted study resumes here
        }
        fs::remove_all(work, error);
    }
    writeCsv(csv, columns, rows);
    writeOutputs(folder, study, rows);
    if (!options.quiet)
        std::printf("wrote %s: study.csv (%zu runs, %zu failed), pareto.png, pareto_probes.png, error_vs_elements.png, "
                    "study.md\n",
                    folder.string().c_str(), rows.size(), failed);
    return 0;
}

}  // namespace rad::cli
