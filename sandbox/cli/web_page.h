// The web page of a solve's iteration history (`radiosity export OUT_DIR FILE.html`): one
// self-contained HTML file that works from file:// with no network. three.js (sandbox/web's
// pinned npm package, build/three.cjs) is inlined into it at export time, with the bake of
// cli/gltf_bake.h (the same vertices and COLOR_0 as the .glb: what `radiosity render` shows)
// and, per frame, each element's B. The page: an orbit camera (drag, wheel) starting at the
// scene's camera, an iteration slider with play/pause over the frames, the convergence chart
// (log10 residual against iteration, convergence.csv) with a marker at the shown iteration,
// the element under the mouse with its B, and the method (kernels), mesh and times of run.json.
// Text in English or Czech (lang "en" or "cs").
// For scripts and tests: URL fragment #iteration=K (or #iteration=last) moves the slider there
// as a user would; the page writes data-ready, data-iteration and data-first-frame-ms
// (milliseconds from the start of the script to its first drawn frame) on <body>.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "cli/gltf_bake.h"

namespace rad::cli {

// The folder holding three.cjs (sandbox/web/node_modules/three/build); a UserError naming it
// when it is missing.
std::filesystem::path threeJsFile();

// Writes the page through a temporary file beside it, renamed when complete.
void writeWebPage(const std::filesystem::path& file, const SolveFolder& solved, const Baked& baked,
                  const std::vector<BakeFrame>& frames, const std::string& lang);

}  // namespace rad::cli
