// `radiosity render`: a solved scene as a picture, headless, by rays.
//   radiosity render OUT_DIR [--display SPEC] [--camera px,py,pz,lx,ly,lz] [--size WxH]
//                    [--out FILE.png] [--aa N] [--seed N] [--threads N] [--quiet]
// OUT_DIR is a `radiosity solve` output folder: the mesh is rebuilt from run.json (the scene
// file and the mesher's full spec, through the driver, so it is the same mesh element for
// element) and B is read from elements.csv (written as shortest round-trip decimals: the
// same doubles). Each pixel's rays (N x N per pixel, stratified) hit an element and the
// display kernel (core/display.h, default gouraud) says what radiosity is seen there; the
// image is tone-mapped (lessons/render.h) and written as PNG (default OUT_DIR/render.png).
// The camera is --camera, else the scene file's, else one that sees the whole scene.
// Exit status: 0 success, 2 bad input (one line naming what is wrong).
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct RenderOptions {
    std::string folder;              // the solve output folder
    std::string display = "gouraud"; // NAME[:key=value,...]
    std::string camera;              // "px,py,pz,lx,ly,lz" ("": the scene's)
    std::string size = "640x480";    // WxH
    std::string out;                 // default: FOLDER/render.png
    int aa = 0;                      // rays per pixel per axis (0: 1 for final_gather, else 3)
    std::uint64_t seed = 1;
    int threads = 0;
    bool quiet = false;
};

void addRenderOptions(CLI::App& command, RenderOptions& options);
int runRenderCommand(const RenderOptions& options);

}  // namespace rad::cli
