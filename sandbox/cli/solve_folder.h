// A `radiosity solve` output folder read back, for the commands that show or export it
// (`radiosity render`, `radiosity export`). The mesh is rebuilt from run.json (the scene
// file and the mesher's full spec, through the driver: the same mesh element for element),
// or, when the solve refined it, read from solution.vtp; B is read from elements.csv
// (shortest round-trip decimals: the same doubles) and checked against the mesh, so a scene
// file changed since the solve is an error rather than a wrong picture. Snapshots
// (snapshots/iteration_NNNNNN.vtp) are listed and read on demand.
// Every failure is a UserError naming the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/context.h"
#include "core/types.h"

namespace rad::cli {

// A file's whole contents, or a UserError naming it.
std::string readWholeFile(const std::filesystem::path& file);

struct SolveFolder {
    std::filesystem::path folder;
    std::shared_ptr<const Scene> scene;
    nlohmann::json run;           // run.json as written by the solve
    Mesh mesh;                    // the final mesh
    bool refined = false;         // the mesh was read from solution.vtp (a refining mesher)
    std::vector<Rgb> radiosity;   // B per element of the final solution (elements.csv)
};

// Reads FOLDER (run.json, the scene it names, elements.csv; solution.vtp when refined).
SolveFolder loadSolveFolder(const std::filesystem::path& folder, const RunContext& context, std::uint64_t seed,
                            int threads);

struct SnapshotFile {
    long iteration = 0;
    std::filesystem::path file;
};
// The folder's snapshots/iteration_NNNNNN.vtp, by iteration (none: empty).
std::vector<SnapshotFile> listSnapshots(const std::filesystem::path& folder);
// B per element of one snapshot (its cell array `radiosity`); a snapshot of another mesh
// than `mesh` (a refining mesher's earlier one) is a UserError naming the file.
std::vector<Rgb> readSnapshotRadiosity(const SnapshotFile& snapshot, const Mesh& mesh);

// A display kernel's sample key for a world point: its coordinates' bits hashed. `radiosity
// render` hits the same point for the same sub-pixel on any thread, and `radiosity export`
// evaluates the display at the mesh's vertices with the same key, so a random display kernel
// gives both the same value at the same point.
std::uint64_t displayKey(const Vec3& point);

}  // namespace rad::cli
