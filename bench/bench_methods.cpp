// Every method on every scene, each kernel on its own defaults, as a user meets it: whole
// `radiosity solve` processes (bench_process.h) for every combination the registry allows of
//     mesher x form-factor kernel x solver
// (a solver whose traits say it stores no form factors, FormFactorAccess::None, runs once per
// mesher, with no form-factor kernel), on every shipped scene with a reference or a closed form.
// Per run: elements, the worst face (core/faces.h) with its name, the area-weighted mean face
// error, the worst surface, the mean probe error, wall and CPU seconds, peak memory; on a
// furnace (a closed room of one reflectance rho and one emission E, where B = E / (1 - rho) on
// every element, for any mesh) also the worst element's error, the worst |B - B*| / SE for a
// solver that reports standard errors, and the energy sum_i A_i B_i against
// sum_i A_i E_i / (1 - rho).
//
// Targets (issue 22), each printed with the runs that miss it:
//   T1 Cornell box, every mesher but `none`, every solver and form-factor kernel: worst face
//      <= 5%, mean face error <= 1%, each run under 60 s.
//   T2 furnaces (rho 0.5 shipped, rho 0.99 written by this program), every mesher: every
//      deterministic solver within 1% on every element at rho 0.5, every stochastic one within
//      2% and within 3 of its reported standard errors; at rho 0.99 every solver's area mean
//      within 1% and every element within 5%.
//   T3 no solver creates energy: sum A B never exceeds sum A E / (1 - rho) by more than its
//      stated error (deterministic: the residual bound |r| / (1 - rho); stochastic: 3 standard
//      errors of the sum), or the run warned about it.
//   T4 Gauss-Seidel's mean face error on hemicube rows at most 1.25x Southwell's, same mesher.
//
//   bench_methods [--short] [--scenes NAME,NAME] [--limit SECONDS] [--markdown FILE] [--check]
//                 [--list-misses FILE] [--form-factors NAME,NAME]
// --form-factors: only these form-factor kernels (default: every one; --short: the default one).
// --short: the Cornell box and the shipped furnace (rho 0.5), each solver on the default form
//   factors (hemicube) only: the ctest (about 3 minutes on this machine). --markdown: the tables as docs/methods.md. --check: exit 1
//   when a target is missed by a run not listed in bench/methods_known_failures.txt (the
//   misses issue 22 is mending; a listed run that now meets its targets is printed, so the
//   list only shrinks). --list-misses: write the runs that miss a target in that list's format.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_process.h"
#include "core/driver.h"
#include "core/registry.h"
#include "core/stages.h"
#include "io/output.h"

using namespace rad;
namespace fs = std::filesystem;

namespace {

constexpr double kFloatRounding = 1e-6;

struct SceneCase {
    std::string name;  // as printed
    fs::path file;
    bool cornell = false;        // T1 and T4
    double furnace_rho = -1.0;   // a furnace: B = E / (1 - rho) everywhere (-1: not a furnace)
    double furnace_e = 0.0;
};

struct Combination {
    std::string mesher, form_factors, solver;  // form_factors empty: the solver stores none
    bool stochastic = false;
};

struct Result {
    const SceneCase* scene = nullptr;
    Combination c;
    bench::Process p;
    long elements = 0;
    double face_max = NAN, face_mean = NAN, surface_max = NAN, probes = NAN;
    std::string worst_face;
    double element_max = NAN;   // furnace: max_i max_c |B_ic - B*| / B*
    double area_mean = NAN;     // furnace: |sum A B / sum A - B*| / B*, worst channel
    double z_max = NAN;         // furnace, stochastic: max_i max_c |B_ic - B*| / SE_ic
    double beyond_3se = NAN;    // furnace, stochastic: the share of (element, channel) more than 3 SE off
    double energy_excess = NAN; // furnace: sum A B / sum A B* - 1, worst channel
    double energy_allowed = NAN;
    bool warned_energy = false;
    std::vector<std::string> misses;  // targets missed, "T1: worst face 7.3% > 5%"
};

std::string label(const Combination& c) {
    return c.mesher + " + " + (c.form_factors.empty() ? std::string("(own)") : c.form_factors) + " + " + c.solver;
}
std::string key(const Result& r) { return r.scene->name + " | " + label(r.c); }

std::string percent(double v) {
    if (!std::isfinite(v)) return "-";
    char text[32];
    std::snprintf(text, sizeof text, v < 0.001 ? "%.2g%%" : "%.3g%%", 100.0 * v);
    return text;
}

// A copy of the shipped furnace with reflectance `rho`, written beside the runs' folders.
fs::path writeFurnace(const fs::path& shipped, double rho, const fs::path& folder) {
    std::ifstream in(shipped);
    nlohmann::json scene = nlohmann::json::parse(in);
    for (auto& s : scene["surfaces"]) s["reflectance"] = rho;
    char name[64];
    std::snprintf(name, sizeof name, "furnace_rho_%g", rho);
    scene["description"] = std::string("bench_methods: the shipped furnace cube with reflectance ") + name;
    const fs::path file = folder / (std::string(name) + ".json");
    std::ofstream(file) << scene.dump(2) << '\n';
    return file;
}

void measureFurnace(Result& r, const fs::path& elements_csv) {
    const double exact = r.scene->furnace_e / (1.0 - r.scene->furnace_rho);
    double area = 0.0, sum[3] = {0, 0, 0}, se_sum[3] = {0, 0, 0};
    r.element_max = 0.0;
    bool any_se = false;
    double beyond = 0.0, judged = 0.0;
    for (const auto& row : readCsvRows(elements_csv)) {
        const double a = std::stod(row.at("area"));
        area += a;
        for (int c = 0; c < 3; ++c) {
            const char* channel[3] = {"r", "g", "b"};
            const double b = std::stod(row.at(std::string("radiosity_") + channel[c]));
            sum[c] += a * b;
            r.element_max = std::max(r.element_max, std::isfinite(b) ? std::abs(b - exact) / exact : INFINITY);
            const auto se = row.find(std::string("standard_error_") + channel[c]);
            if (se != row.end()) {
                const double s = std::stod(se->second);
                any_se = true;
                se_sum[c] += a * a * s * s;
                const double z = s > 0.0 ? std::abs(b - exact) / s : (b == exact ? 0.0 : INFINITY);
                r.z_max = std::isnan(r.z_max) ? z : std::max(r.z_max, z);
                beyond += z > 3.0;
                ++judged;
            }
        }
    }
    if (judged > 0.0) r.beyond_3se = beyond / judged;
    if (!(area > 0.0)) return;
    r.area_mean = r.energy_excess = 0.0;
    double se_relative = 0.0;
    for (int c = 0; c < 3; ++c) {
        r.area_mean = std::max(r.area_mean, std::abs(sum[c] / area - exact) / exact);
        r.energy_excess = std::max(r.energy_excess, sum[c] / (area * exact) - 1.0);
        se_relative = std::max(se_relative, std::sqrt(se_sum[c]) / (area * exact));
    }
    // The solver's own statement of its error: 3 standard errors of the sum, or the residual bound.
    const double residual = r.p.report.value("residual", 0.0);
    // Below kFloatRounding / (1 - rho) the sum cannot tell: F is stored in single precision (a row
    // sum is 1 to within about 1e-7), and 1 / (1 - rho) multiplies what it misses.
    const double rounding = kFloatRounding / (1.0 - r.scene->furnace_rho);
    r.energy_allowed = std::max(rounding, any_se ? 3.0 * se_relative : residual / (1.0 - r.scene->furnace_rho) / exact);
    for (const auto& w : r.p.report.value("warnings", nlohmann::json::array()))
        if (w.is_string() && w.get<std::string>().find("energy") != std::string::npos) r.warned_energy = true;
}

void judge(Result& r, double limit_s) {
    char text[200];
    auto miss = [&](const char* format, auto... values) {
        std::snprintf(text, sizeof text, format, values...);
        r.misses.push_back(text);
    };
    if (!r.p.ok) {
        miss("ran: %s", r.p.failure.substr(0, 150).c_str());
        return;
    }
    if (r.scene->cornell && r.c.mesher != "none") {
        if (!(r.face_max <= 0.05)) miss("T1: worst face %s > 5%%", percent(r.face_max).c_str());
        if (!(r.face_mean <= 0.01)) miss("T1: mean face error %s > 1%%", percent(r.face_mean).c_str());
        if (!(r.p.wall < limit_s)) miss("T1: %.1f s >= %.0f s", r.p.wall, limit_s);
    }
    if (r.scene->furnace_rho >= 0.0) {
        const bool high = r.scene->furnace_rho > 0.9;
        if (high) {
            if (!(r.area_mean <= 0.01)) miss("T2: area mean off by %s > 1%%", percent(r.area_mean).c_str());
            if (!(r.element_max <= 0.05)) miss("T2: an element off by %s > 5%%", percent(r.element_max).c_str());
        } else if (r.c.stochastic) {
            if (!(r.element_max <= 0.02)) miss("T2: an element off by %s > 2%%", percent(r.element_max).c_str());
            if (!(r.z_max <= 3.0)) miss("T2: an element %.3g standard errors off > 3", r.z_max);
        } else if (!(r.element_max <= 0.01)) {
            miss("T2: an element off by %s > 1%%", percent(r.element_max).c_str());
        }
        if (r.energy_excess > r.energy_allowed && !r.warned_energy)
            miss("T3: creates energy: sum A B %s above sum A E/(1-rho), stated error %s, no warning",
                 percent(r.energy_excess).c_str(), percent(r.energy_allowed).c_str());
    }
}

std::set<std::string> readKnownFailures(const fs::path& file) {
    std::set<std::string> out;
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
        if (const std::size_t comment = line.find("  #"); comment != std::string::npos) line.resize(comment);
        if (line.empty() || line[0] == '#') continue;
        out.insert(line);
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    bool short_run = false, check = false;
    double limit_s = 60.0;
    std::string only_scenes, markdown, list_misses, only_form_factors;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--short") short_run = true;
        else if (a == "--check") check = true;
        else if (k + 1 < argc && a == "--scenes") only_scenes = argv[++k];
        else if (k + 1 < argc && a == "--limit") limit_s = std::atof(argv[++k]);
        else if (k + 1 < argc && a == "--markdown") markdown = argv[++k];
        else if (k + 1 < argc && a == "--list-misses") list_misses = argv[++k];
        else if (k + 1 < argc && a == "--form-factors") only_form_factors = "," + std::string(argv[++k]) + ",";
        else {
            std::fprintf(stderr,
                         "bench_methods: unknown option %s\n"
                         "usage: bench_methods [--short] [--scenes NAME,NAME] [--limit SECONDS] [--markdown FILE] [--check] "
                         "[--list-misses FILE] [--form-factors NAME,NAME]\n",
                         a.c_str());
            return 2;
        }
    }
    const auto radiosity = bench::radiosityBeside(argv[0]);
    if (!radiosity) {
        std::fprintf(stderr, "bench_methods: no radiosity program beside this one\n");
        return 2;
    }
    const fs::path source(RAD_SOURCE_DIR);
    const fs::path work = fs::temp_directory_path() / ("bench_methods." + std::to_string(getpid()));
    fs::create_directories(work);

    // ---- the scenes ----------------------------------------------------------------------
    std::vector<SceneCase> scenes;
    scenes.push_back({"cornell_box", source / "scenes/cornell_box/cornell_box.json", true});
    scenes.push_back({"furnace_cube", source / "scenes/furnace_cube/furnace_cube.json", false, 0.5, 1.0});
    if (!short_run) {
        scenes.push_back({"furnace_rho_0.99", writeFurnace(scenes.back().file, 0.99, work), false, 0.99, 1.0});
        for (const char* name : {"cornell_box_empty", "cube_room", "teapot_box", "square_shadow", "shadow_plates",
                                 "parallel_squares", "perpendicular_squares"})
            scenes.push_back({name, source / "scenes" / name / (std::string(name) + ".json")});
        std::vector<fs::path> hard;
        for (const auto& entry : fs::directory_iterator(source / "scenes/hard"))
            if (entry.path().extension() == ".json" && entry.path().string().find(".reference.") == std::string::npos)
                hard.push_back(entry.path());
        std::sort(hard.begin(), hard.end());
        for (const fs::path& f : hard) scenes.push_back({"hard/" + f.stem().string(), f});
    }
    if (!only_scenes.empty()) {
        std::vector<SceneCase> kept;
        std::stringstream names(only_scenes);
        std::string name;
        while (std::getline(names, name, ','))
            for (const SceneCase& s : scenes)
                if (s.name == name) kept.push_back(s);
        if (kept.empty()) {
            std::fprintf(stderr, "bench_methods: --scenes %s: none of them is a scene of this benchmark\n",
                         only_scenes.c_str());
            return 2;
        }
        scenes = kept;
    }

    // ---- the combinations the registry allows -------------------------------------------
    std::vector<Combination> combinations;
    for (const std::string& mesher : registry<Mesher>().names())
        for (const auto& [solver, entry] : registry<Solver>().entries()) {
            const bool stochastic = entry.traits.error_model == ErrorModel::Stochastic;
            if (entry.traits.form_factors == FormFactorAccess::None) {
                combinations.push_back({mesher, "", solver, stochastic});
                continue;
            }
            for (const std::string& ff : registry<FormFactorKernel>().names())
                if (only_form_factors.empty() ? (!short_run || ff == DefaultKernels::form_factors)
                                              : only_form_factors.find("," + ff + ",") != std::string::npos)
                    combinations.push_back({mesher, ff, solver, stochastic});
        }

    const std::size_t total = scenes.size() * combinations.size();
    std::printf("bench_methods: %zu scenes x %zu combinations = %zu whole `radiosity solve` processes, each kernel on "
                "its defaults, %.0f s limit each\n",
                scenes.size(), combinations.size(), total, limit_s);
    std::vector<Result> results;
    std::size_t done = 0;
    for (const SceneCase& scene : scenes)
        for (const Combination& c : combinations) {
            Result r;
            r.scene = &scene;
            r.c = c;
            std::vector<std::string> args{scene.file.string(), "--mesher", c.mesher, "--solver", c.solver};
            if (!c.form_factors.empty()) args.insert(args.end(), {"--form-factors", c.form_factors});
            const fs::path run_dir = work / "run";
            fs::remove_all(run_dir);
            fs::create_directories(run_dir);
            r.p = bench::runSolve(*radiosity, args, run_dir, 2.0 * limit_s);
            if (r.p.ok) {
                const nlohmann::json& rep = r.p.report;
                r.elements = rep.value("elements", 0L);
                if (rep.contains("error")) {
                    const nlohmann::json& e = rep["error"];
                    auto number = [&](const char* k) { return e.contains(k) && e[k].is_number() ? e[k].get<double>() : NAN; };
                    r.face_max = number("face_max");
                    r.face_mean = number("face_mean");
                    r.surface_max = number("surface_max");
                    r.probes = number("probe_smooth_l1");
                    r.worst_face = e.value("worst_face", std::string());
                }
                if (scene.furnace_rho >= 0.0) measureFurnace(r, run_dir / "out" / "elements.csv");
            }
            judge(r, limit_s);
            ++done;
            std::fprintf(stderr, "[%zu/%zu] %s | %s: %s\n", done, total, scene.name.c_str(), label(c).c_str(),
                         r.p.ok ? "" : r.p.failure.substr(0, 120).c_str());
            results.push_back(std::move(r));
        }
    fs::remove_all(work);

    // T4: Gauss-Seidel against Southwell on hemicube rows, per Cornell mesher.
    for (Result& gs : results) {
        if (!gs.scene->cornell || gs.c.solver != "gauss_seidel" || gs.c.form_factors != "hemicube") continue;
        for (const Result& sw : results)
            if (sw.scene == gs.scene && sw.c.solver == "southwell" && sw.c.form_factors == "hemicube" &&
                sw.c.mesher == gs.c.mesher && sw.p.ok && gs.p.ok && !(gs.face_mean <= 1.25 * sw.face_mean)) {
                char text[160];
                std::snprintf(text, sizeof text, "T4: mean face error %s > 1.25 x southwell's %s", percent(gs.face_mean).c_str(),
                              percent(sw.face_mean).c_str());
                gs.misses.push_back(text);
            }
    }

    // ---- the tables ----------------------------------------------------------------------
    std::ostringstream md;
    md << "# Every method on its defaults\n\n"
          "Made by `build/bin/bench_methods --markdown docs/methods.md` (bench/bench_methods.cpp): every "
          "combination of mesher x form-factor kernel x solver that the registry allows, each kernel on its own "
          "defaults, as whole `radiosity solve` processes on this 2-core machine. Errors against each scene's "
          "reference (`reference.json`): the worst face (a surface's maximal connected sets of coplanar polygons: "
          "a block has five) with its name, the area-weighted mean face error, the mean probe error (Gouraud). "
          "On a furnace (B = E / (1 - rho) on every element): the worst element, the worst element in its own "
          "standard errors (max SE) and the share of elements more than 3 of them off (> 3 SE; about 0.27% "
          "for honest Gaussian errors, so the largest of N elements passes 3 SE once N is a few hundred), "
          "and the energy sum A B against sum A E / (1 - rho).\n\n";
    for (const SceneCase& scene : scenes) {
        md << "## " << scene.name << "\n\n";
        const bool furnace = scene.furnace_rho >= 0.0;
        md << "| mesher | form factors | solver | elements | worst face | face | mean | probes | wall s | MB |"
           << (furnace ? " worst element | max SE | > 3 SE | energy |" : "") << " misses |\n";
        md << "|---|---|---|---|---|---|---|---|---|---|" << (furnace ? "---|---|---|---|" : "") << "---|\n";
        for (const Result& r : results) {
            if (r.scene != &scene) continue;
            char row[600];
            std::snprintf(row, sizeof row, "| %s | %s | %s | %ld | %s | %s | %s | %s | %.2f | %.0f |", r.c.mesher.c_str(),
                          r.c.form_factors.empty() ? "(own)" : r.c.form_factors.c_str(), r.c.solver.c_str(), r.elements,
                          percent(r.face_max).c_str(), r.worst_face.empty() ? "-" : r.worst_face.c_str(),
                          percent(r.face_mean).c_str(), percent(r.probes).c_str(), r.p.wall, r.p.peak / 1e6);
            md << row;
            if (furnace) {
                char z[32] = "-", energy[32] = "-";
                if (std::isfinite(r.z_max)) std::snprintf(z, sizeof z, "%.2g", r.z_max);
                if (std::isfinite(r.energy_excess)) std::snprintf(energy, sizeof energy, "%+.3g%%", 100.0 * r.energy_excess);
                md << ' ' << percent(r.element_max) << " | " << z << " | " << percent(r.beyond_3se) << " | " << energy << " |";
            }
            std::string misses;
            for (const std::string& m : r.misses) misses += (misses.empty() ? "" : "; ") + m;
            md << ' ' << (misses.empty() ? "" : misses) << " |\n";
        }
        md << '\n';
    }

    // ---- the targets ---------------------------------------------------------------------
    const std::set<std::string> known = readKnownFailures(source / "bench/methods_known_failures.txt");
    std::size_t missing = 0, unexpected = 0, now_pass = 0;
    md << "## Targets\n\n";
    std::printf("\n%s", md.str().c_str());
    for (const Result& r : results) {
        const bool listed = known.count(key(r)) > 0;
        if (r.misses.empty()) {
            if (listed) {
                ++now_pass;
                std::printf("now meets its targets (remove it from bench/methods_known_failures.txt): %s\n", key(r).c_str());
            }
            continue;
        }
        ++missing;
        if (!listed) ++unexpected;
    }
    char summary[400];
    std::snprintf(summary, sizeof summary,
                  "%zu of %zu runs meet every target that applies to them; %zu miss one (%zu not in "
                  "bench/methods_known_failures.txt); %zu listed runs now pass. Overall: %s\n",
                  results.size() - missing, results.size(), missing, unexpected, now_pass, missing == 0 ? "PASS" : "FAIL");
    std::printf("%s", summary);
    if (!markdown.empty()) {
        md << summary << '\n';
        std::ofstream(markdown) << md.str();
        std::printf("wrote %s\n", markdown.c_str());
    }
    if (!list_misses.empty()) {  // the runs that miss a target now, in the known-failures format
        std::ofstream out(list_misses);
        out << "# Runs of bench_methods that miss a target of issue 22 (written by bench_methods --list-misses):\n"
               "# `bench_methods --check` (the ctest bench.methods_short) fails on a miss not listed here.\n"
               "# Each line: SCENE | MESHER + FORM FACTORS + SOLVER, then what it missed when listed.\n";
        for (const Result& r : results)
            if (!r.misses.empty()) out << key(r) << "  # " << r.misses.front() << '\n';
        std::printf("wrote %s\n", list_misses.c_str());
    }
    if (check && unexpected > 0) {
        for (const Result& r : results)
            if (!r.misses.empty() && !known.count(key(r))) std::printf("unexpected miss: %s: %s\n", key(r).c_str(), r.misses.front().c_str());
        return 1;
    }
    return 0;
}
