#include "cli/export_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>

#include <tbb/task_arena.h>

#include "cli/gltf_bake.h"
#include "cli/interrupt.h"
#include "cli/progress.h"
#include "cli/solve_folder.h"
#include "cli/web_page.h"
#include "core/display.h"

namespace fs = std::filesystem;

namespace rad::cli {

namespace {

// The snapshots --iterations names ("all" or "K,K,..."), in iteration order.
std::vector<SnapshotFile> chooseSnapshots(const std::string& spec, const fs::path& folder) {
    const std::vector<SnapshotFile> snapshots = listSnapshots(folder);
    if (snapshots.empty())
        throw UserError((folder / "snapshots").string() + ": no snapshots to export with --iterations (solve with "
                        "--snapshots or --snapshot-every K)");
    if (spec == "all") return snapshots;
    std::set<long> wanted;
    std::stringstream in(spec);
    std::string field;
    while (std::getline(in, field, ',')) {
        char* end = nullptr;
        const long k = std::strtol(field.c_str(), &end, 10);
        if (field.empty() || end != field.c_str() + field.size() || k < 0)
            throw UserError("--iterations: '" + field + "' is not an iteration (expected 'all' or whole numbers K,K,...)");
        wanted.insert(k);
    }
    if (wanted.empty()) throw UserError("--iterations: expected 'all' or whole numbers K,K,...");
    std::vector<SnapshotFile> out;
    for (long k : wanted) {
        const auto it = std::find_if(snapshots.begin(), snapshots.end(), [&](const SnapshotFile& s) { return s.iteration == k; });
        if (it == snapshots.end()) {
            std::string have;
            for (const SnapshotFile& s : snapshots) have += (have.empty() ? "" : ", ") + std::to_string(s.iteration);
            throw UserError((folder / "snapshots").string() + ": no snapshot of iteration " + std::to_string(k) +
                            " (--iterations; there are " + have + ")");
        }
        out.push_back(*it);
    }
    return out;
}

// The frames of an export: the final solution, or the snapshots --iterations names (a page
// without --iterations: every snapshot, when there are any).
std::vector<BakeFrame> chooseFrames(const SolveFolder& solved, const std::string& iterations, bool page) {
    std::vector<BakeFrame> frames;
    const bool every_snapshot = page && iterations.empty() && !listSnapshots(solved.folder).empty();
    if (iterations.empty() && !every_snapshot) {
        frames.push_back({"solution", solved.run.value("iterations", -1L), solved.radiosity});
        return frames;
    }
    for (const SnapshotFile& snapshot : chooseSnapshots(every_snapshot ? "all" : iterations, solved.folder))
        frames.push_back({"iteration " + std::to_string(snapshot.iteration), snapshot.iteration,
                          readSnapshotRadiosity(snapshot, solved.mesh)});
    return frames;
}

std::string solverSpec(const SolveFolder& solved) {
    const nlohmann::json& run = solved.run;
    return run.contains("kernels") && run["kernels"].contains("solver") ? run["kernels"]["solver"].value("spec", "") : "";
}

}  // namespace

void addExportOptions(CLI::App& command, ExportOptions& options) {
    command.add_option("folder", options.folder, "a `radiosity solve` output folder")->required();
    command.add_option("file", options.file, "FILE.glb, FILE.gltf (with FILE.bin beside it) or FILE.html (one self-contained page)")->required();
    command.add_option("--display", options.display,
                       "display kernel NAME[:key=value,...] for the vertex colours: gouraud (default), flat, final_gather");
    command.add_option("--iterations", options.iterations,
                       "K,K,...|all: one node per snapshot (hidden but the last), from the solve's snapshots/");
    command.add_option("--lang", options.lang, "the page's language: en (default) or cs");
    command.add_option("--compare", options.compare,
                       "B_DIR: a page of two solutions side by side (OUT_DIR as A, B_DIR as B), linked cameras and slider");
    command.add_option("--seed", options.seed, "seed of a random display (the same seed gives the same file)");
    command.add_option("--threads", options.threads, "threads (default: every core)")->check(CLI::Range(0, 1024));
    command.add_flag("--quiet", options.quiet, "no progress or summary on stderr");
}

int runExportCommand(const ExportOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    const fs::path folder = options.folder, file = options.file;
    const std::string extension = file.extension().string();
    const bool page = extension == ".html";
    if (extension != ".glb" && extension != ".gltf" && !page)
        throw UserError(file.string() + ": unknown export format '" + extension + "' (expected .glb, .gltf or .html)");
    if (options.lang != "en" && options.lang != "cs")
        throw UserError("--lang: '" + options.lang + "' is not a language of the page (en, cs)");
    if (page) threeJsFile();  // missing three.js is an error before any work
    if (!options.compare.empty() && !page)
        throw UserError("--compare " + options.compare + ": only a page (FILE.html) shows two solutions side by side");
    if (file.has_parent_path() && !fs::is_directory(file.parent_path()))
        throw UserError(file.parent_path().string() + ": no such folder for " + file.filename().string());
    if (fs::is_directory(file)) throw UserError(file.string() + ": is a folder");
    const DisplayChoice display = chooseDisplay(options.display, "--display");

    ProgressLine progress(options.quiet);
    const RunContext context = commandContext(progress, options.seed, options.threads, options.quiet);
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    BakeStatistics statistics;
    std::size_t elements = 0;
    arena.execute([&] {
        const SolveFolder solved = loadSolveFolder(folder, context, options.seed, options.threads);
        elements = solved.mesh.size();
        const std::vector<BakeFrame> frames = chooseFrames(solved, options.iterations, page);
        if (page) {
            const Baked baked = bakeScene(solved, display, frames, context);
            if (options.compare.empty()) {
                writeWebPage(file, solved, baked, frames, options.lang);
            } else {
                const SolveFolder other = loadSolveFolder(options.compare, context, options.seed, options.threads);
                const std::vector<BakeFrame> other_frames = chooseFrames(other, options.iterations, page);
                const Baked other_baked = bakeScene(other, display, other_frames, context);
                writeWebPage(file,
                             {PageSide{&solved, &baked, &frames, "A: " + solverSpec(solved)},
                              PageSide{&other, &other_baked, &other_frames, "B: " + solverSpec(other)}},
                             options.lang);
            }
            statistics.frames = frames.size();
            for (const BakedSurface& s : baked.surfaces) {
                statistics.vertices += s.positions.size() / 3;
                statistics.triangles += s.indices.size() / 3;
                statistics.geometry_bytes += (s.positions.size() + s.normals.size()) * sizeof(float) + s.indices.size() * 4;
                for (const auto& c : s.colours) statistics.colour_bytes += c.size() * sizeof(std::uint16_t);
            }
            statistics.meshes = baked.surfaces.size();
        } else {
            exportGltf(file, solved, display, frames, context, statistics);
        }
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!options.quiet) {
        char line[512];
        std::snprintf(line, sizeof line,
                      "exported %zu elements, %zu frame(s) to %s in %.3f s: %zu meshes, %zu vertices, %zu triangles; "
                      "geometry %zu bytes, colours %zu bytes (%.2f bytes per element per frame)",
                      elements, statistics.frames, file.string().c_str(), seconds, statistics.meshes, statistics.vertices,
                      statistics.triangles, statistics.geometry_bytes, statistics.colour_bytes,
                      double(statistics.colour_bytes) / double(std::max<std::size_t>(1, elements * statistics.frames)));
        std::cerr << line << '\n';
    }
    return 0;
}

}  // namespace rad::cli
