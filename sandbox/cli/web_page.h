// The web page of a solve's iteration history (`radiosity export OUT_DIR FILE.html`): one
// self-contained HTML file that works from file:// with no network. three.js (sandbox/web's
// pinned npm package, build/three.cjs) is inlined into it at export time, with the bake of
// cli/gltf_bake.h (the same vertices and COLOR_0 as the .glb: what `radiosity render` shows)
// and, per frame, each element's B. The page: an orbit camera (drag, wheel) starting at the
// scene's camera, an iteration slider with play/pause over the frames, the convergence chart
// (log10 residual against iteration, convergence.csv) with a marker at the shown iteration,
// the element under the mouse with its B, and the method (kernels), mesh and times of run.json.
// Text in English or Czech (lang "en" or "cs"). Several solutions side by side: below.
// For scripts and tests: URL fragment #iteration=K (or #iteration=last) moves the slider there
// as a user would, &pick=X,Y puts the mouse at (X, Y), fractions of the (first) scene view,
// and #benchmark=N draws N frames of a full orbit and writes their rate as data-fps; the page
// writes data-ready, data-iteration and data-first-frame-ms (milliseconds from the start of
// the script to its first drawn frame) on <body>.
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

// The page of two (or more) solutions side by side, the lecture figure of a compare-mode
// export: one pane per side with its caption, linked cameras (one orbit) and one slider over
// every side's iterations (each side shows its last frame at or before the slider's
// iteration), every side's curve on the chart, each side's method and times.
struct PageSide {
    const SolveFolder* solved;
    const Baked* baked;
    const std::vector<BakeFrame>* frames;
    std::string label;  // the pane's caption, e.g. "A: gauss_seidel:step=row"
};
void writeWebPage(const std::filesystem::path& file, const std::vector<PageSide>& sides, const std::string& lang);

}  // namespace rad::cli
