// `radiosity study`: what accuracy costs in time. Sweeps meshers x form-factor kernels x
// solvers (with their parameters and tolerances) x seeds over one scene; runs every
// configuration as its own `radiosity solve` process (timed from outside, as a user waits
// for it: wall and CPU seconds, peak memory; no cache carried from one to the next), reads
// its run.json (the error against the scene's reference) and writes
//   study.csv             one row per run, every kernel parameter in its own column;
//   pareto.png            worst surface error against total time, log-log, one series per
//                         method, the Pareto front drawn; pareto_probes.png the same for the
//                         mean probe error; error_vs_elements.png;
//   study.md              the Pareto-optimal configurations, and for each target error the
//                         fastest configuration that reached it.
// Resumable: configurations already in study.csv are skipped. One configuration that fails
// (an error, a timeout) is reported in its row; the study goes on.
//
// STUDY.json:
//   { "description": "...",                         (optional)
//     "scene": "../scenes/cornell_box/cornell_box.json",   (relative to the study file)
//     "seeds": 1,            (optional: runs per configuration of a random kernel, seeds 1..N)
//     "threads": 0,          (optional: --threads of each run)
//     "budget_s": 300,       (optional: a run taking longer is stopped and reported)
//     "targets": [0.1, 0.03, 0.01, 0.003],   (optional: errors of study.md's table)
//     "blocks": [ { "name": "...", "mesher": [SPEC, ...], "form_factors": [SPEC, ...],
//                   "solver": [SPEC, ...],
//                   "display": [SPEC, ...] }, ... ] }   (optional: the display kernels the
//                                                          probes are read through, e.g.
//                                                          "final_gather:samples=256"; default
//                                                          Gouraud; each block: every combination)
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct StudyOptions {
    std::string study_file;  // STUDY.json, or empty with the quick-grid flags
    std::string out;         // default: the study file's name without .json, in the current folder
    // Quick grid (instead of a file):
    std::string scene;
    std::vector<std::string> meshers, form_factors, solvers, displays;
    int seeds = 0, threads = -1;
    double budget_s = 0;
    bool fresh = false, quiet = false, figures_only = false;
};

void addStudyOptions(CLI::App& command, StudyOptions& options);
// Returns the exit status: 0 when every configuration ran (failed ones are in their rows), 2 for bad input.
int runStudy(const StudyOptions& options, const char* self);

}  // namespace rad::cli
