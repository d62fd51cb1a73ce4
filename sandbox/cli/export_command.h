// `radiosity export`: a solve output folder taken out of the sandbox.
//   radiosity export OUT_DIR FILE.glb|FILE.gltf|FILE.html [--display SPEC]
//                    [--iterations K,K,...|all] [--lang en|cs] [--compare B_DIR] [--seed N] [--threads N] [--quiet]
// FILE.glb / FILE.gltf (+ FILE.bin): the glTF 2.0 bake of cli/gltf_bake.h (COLOR_0 is what
// `radiosity render` shows at each vertex, with its exposure and tone map); the final solution,
// or with --iterations one node per snapshot.
// FILE.html: the self-contained page of cli/web_page.h, over every snapshot (or those
// --iterations names; the final solution alone when the solve wrote none), text in --lang;
// with --compare B_DIR, OUT_DIR and B_DIR side by side (the lecture figure: linked cameras and slider).
// --iterations needs the solve's snapshots (`radiosity solve --snapshots` or
// --snapshot-every K). Exit status: 0 success, 2 bad input (one line naming the file; nothing
// is left half-written).
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct ExportOptions {
    std::string folder;               // the solve output folder
    std::string file;                 // .glb, .gltf
    std::string display = "gouraud";  // NAME[:key=value,...]
    std::string iterations;           // "" (the final solution; a page: every snapshot), "all" or "K,K,..."
    std::string lang = "en";          // the page's language: en, cs
    std::string compare;              // a page: a second solve folder, shown beside the first
    std::uint64_t seed = 1;
    int threads = 0;
    bool quiet = false;
};

void addExportOptions(CLI::App& command, ExportOptions& options);
int runExportCommand(const ExportOptions& options);

}  // namespace rad::cli
