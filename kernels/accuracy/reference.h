// A mesh-independent reference solution of a scene, and its file `reference.json`.
//
// A reference is what the radiosity of the continuous scene is, measured by a method that
// shares nothing with the radiosity pipeline (accuracy/path_tracer.h: diffuse path tracing
// on Embree), or known in closed form (the furnace). It holds
//   - each surface's area-mean radiosity B_S = (1 / A_S) integral_S B(x) dA (RGB, W/m^2)
//     with its standard error,
//   - the same per face (core/faces.h: a block's five sides; a surface of one face has its
//     surface's values), and
//   - the radiosity B(p) at a fixed set of probe points on each surface, each with its
//     standard error;
// and where it came from (method, paths, seed, threads, time, the scene file's hash).
// accuracy/error_measure.h compares a solution (mesh + B) with it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/types.h"

namespace rad {

struct ReferenceSurface {
    std::string name;       // the scene's surface name
    double area = 0.0;      // A_S, scene units^2
    Rgb mean{0.0};          // area-mean radiosity B_S, W/m^2
    Rgb standard_error{0.0};  // of `mean` (0 for an analytic value)
    long paths = 0;         // paths that estimated `mean` (0: analytic)
};

// A face's area mean (core/faces.h). Its name is findFaces' name, so that a reference
// computed for another partition of the surfaces is detected.
struct ReferenceFace {
    std::string name;
    int surface = 0;        // index into Reference::surfaces
    double area = 0.0;
    Rgb mean{0.0};
    Rgb standard_error{0.0};
    long paths = 0;         // paths of its own (0: analytic, or the face is its whole surface)
};

struct ReferenceProbe {
    int surface = 0;        // index into Reference::surfaces (= the scene's surface index)
    Vec3 position{0.0};     // on the surface, scene units
    Vec3 normal{0.0};       // the surface's front side there
    Rgb radiosity{0.0};     // B(p), W/m^2
    Rgb standard_error{0.0};
    long paths = 0;
};

struct Reference {
    std::string scene_name;
    std::string scene_hash;  // hashScene() of the scene file(s) it was computed for
    std::string method;      // "path tracing (next-event estimation, Russian roulette)" or "analytic"
    std::vector<ReferenceSurface> surfaces;
    std::vector<ReferenceFace> faces;  // empty in a file of schema 1 (before faces): no face errors
    std::vector<ReferenceProbe> probes;
    nlohmann::json provenance = nlohmann::json::object();  // method, paths, seed, threads, time_s, ...

    nlohmann::json toJson() const;
    static Reference fromJson(const nlohmann::json& json, const std::string& where);
};

// Reads FILE (UserError naming the file on any problem).
Reference readReference(const std::filesystem::path& file);
// Writes FILE under a temporary name and renames it when complete.
void writeReference(const std::filesystem::path& file, const Reference& reference);

// FNV-1a 64 of the scene file and of the OBJ/MTL files it names, as 16 hex digits: a reference
// computed for another version of the scene is detected.
std::string hashScene(const Scene& scene);

// Where a scene's reference lives: `reference.json` in the scene's own folder (scenes/NAME/NAME.json),
// else `STEM.reference.json` beside the scene file (several scenes in one folder).
std::filesystem::path defaultReferencePath(const Scene& scene);
// Is this file a reference (reference.json, STEM.reference.json) rather than a scene? For
// listings of the scene folders.
bool isReferenceFile(const std::filesystem::path& file);

}  // namespace rad
