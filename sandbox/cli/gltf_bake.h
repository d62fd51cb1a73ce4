// The glTF 2.0 bake of a solve output folder (`radiosity export OUT_DIR FILE.glb|FILE.gltf`),
// written with tinygltf. What is in the file:
//   - one mesh per surface, named by it: POSITION, NORMAL (the element's), COLOR_0 and
//     triangle indices (each element fanned from its first corner); a corner shared by
//     elements of the same surface with the same normal and the same colour in every frame
//     is one vertex;
//   - COLOR_0 is what `radiosity render` shows at the vertex: the display kernel's B there
//     (W/m^2; gouraud by default), v = exposure B, d = (v / (1 + v))^(1/2.2) (lessons/render.h
//     toneMap, exposure = automaticExposure of the mesh), stored linear as glTF asks,
//     COLOR_0 = srgbDecode(d), unsigned 16-bit normalised RGBA (A = 1): a viewer's sRGB output
//     shows d again. asset.extras states it (exposure, tone_map, display, scene, kernels);
//   - one unlit material (KHR_materials_unlit, base colour 1): engines show the baked light
//     as it is;
//   - the scene's camera (else the one `radiosity render` picks);
//   - one node per frame: the final solution ("solution"), or with --iterations one node per
//     snapshot named "iteration K" (extras.iteration = K), every one hidden
//     (KHR_node_visibility, visible false) but the last; the frames share positions,
//     normals and indices, only COLOR_0 differs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "cli/solve_folder.h"
#include "core/display.h"

namespace tinygltf {
class Model;
}

namespace rad::cli {

struct BakeFrame {
    std::string name;       // the node's name
    long iteration = -1;    // its iteration (extras.iteration)
    std::vector<Rgb> radiosity;  // B per element of the mesh
};

struct BakeStatistics {
    std::size_t vertices = 0, triangles = 0, meshes = 0, frames = 0;
    std::size_t geometry_bytes = 0;  // positions, normals, indices
    std::size_t colour_bytes = 0;    // COLOR_0 of every frame
};

// The bake before it is a file: per surface its vertices and triangles, per frame the
// colours. Shared by the glTF and the web page.
struct BakedSurface {
    std::string name;
    std::vector<float> positions, normals;            // 3 per vertex
    std::vector<std::vector<std::uint16_t>> colours;  // per frame, 4 per vertex (linear, 16-bit, A = 65535)
    std::vector<std::uint32_t> indices;               // 3 per triangle
    std::vector<std::uint32_t> triangle_element;      // the mesh element each triangle belongs to
};
struct Baked {
    double exposure = 1.0;
    std::string display;                // the display kernel's name
    Camera camera;                      // the scene's, else the one `radiosity render` picks
    double near = 1e-3, far = 1e3;      // clipping planes that hold the scene
    std::vector<BakedSurface> surfaces; // those with elements, in scene order
};
Baked bakeScene(const SolveFolder& solved, const DisplayChoice& display, const std::vector<BakeFrame>& frames,
                const RunContext& context);

// sRGB's decoding of a display value in [0, 1] to linear (IEC 61966-2-1), and its encoding.
double srgbDecode(double encoded);
double srgbEncode(double linear);

// Builds the model (frames in the order given; the last is the visible one).
void bakeGltf(tinygltf::Model& model, const SolveFolder& solved, const DisplayChoice& display,
              const std::vector<BakeFrame>& frames, const RunContext& context, BakeStatistics& statistics);

// Writes `model` to `file` (.glb: one binary file; .gltf: the JSON and STEM.bin beside it),
// through a temporary folder beside it, renamed into place when complete: a failure leaves
// nothing half-written. Throws UserError naming the file.
void writeGltf(tinygltf::Model& model, const std::filesystem::path& file);

// bakeGltf, then writeGltf.
void exportGltf(const std::filesystem::path& file, const SolveFolder& solved, const DisplayChoice& display,
                const std::vector<BakeFrame>& frames, const RunContext& context, BakeStatistics& statistics);

}  // namespace rad::cli
