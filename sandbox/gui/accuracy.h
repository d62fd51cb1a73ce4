// The true error of the sandbox's solutions, against the scene's mesh-independent reference.
//
// The residual says how well the discrete system B = E + diag(rho) F B is solved; it does not
// say how far B is from the light in the room. That is the error against a reference
// (kernels/accuracy/reference.h: the scene's reference.json, rad::defaultReferencePath, made by
// `radiosity reference`), measured by accuracy/error_measure.h: the worst surface error
// (area means) and the mean probe error (the smooth display at the reference's probe points).
// A student sees the residual fall on and on while the error stops at the floor the mesh and
// the form factors leave (or at the reference's own noise).
//
// SceneReference finds and checks the reference of a scene (a reference of another version
// of the scene is not used, and says so). ErrorTracker measures, on the UI thread and a few
// milliseconds a frame, every snapshot a pipeline keeps: the points of its error curves, one
// curve per solve; and the error of the snapshot shown (the status line, the scene view's
// per-element colouring). The probes' holders (rad::locateProbes, most of a measure's cost on
// a large mesh: 35-50 ms of CPU a measure on Lucy's box, up to five a second while solving,
// two thirds of the UI thread's time there) are found once per mesh and kept: keyed by a hash
// of the mesh geometry they depend on, so a new mesh at the address of a freed one is not
// taken for it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "accuracy/error_measure.h"
#include "accuracy/reference.h"
#include "core/driver.h"

namespace sandbox {

// The reference of a scene, or why there is none.
struct SceneReference {
    std::shared_ptr<const rad::Reference> reference;  // null: none usable
    std::filesystem::path path;                       // where it was looked for
    std::string status;  // one line: what it is ("reference: reference.json (path tracing, 128 probes)"), or why none
    std::filesystem::file_time_type modified{};       // of `path` when read (to notice a new file)
    bool file_exists = false;

    bool usable() const { return reference != nullptr; }
    // `path_override` empty: the scene's own (rad::defaultReferencePath).
    static SceneReference load(const rad::Scene& scene, const std::filesystem::path& path_override);
    // True when the file appeared, went away or was rewritten since load().
    bool changedOnDisk() const;
};

// One point of an error curve: the error of one snapshot.
struct ErrorPoint {
    long iteration = 0;
    double time_s = 0;       // since the solve began
    double worst = 0;        // worst face error where measured (ErrorReport::worstError), relative (0.03: 3%)
    bool faces = false;      // `worst` is over faces (else over surfaces)
    double probe_l1 = 0;     // mean probe error (smooth display), relative
};

// The error curves of one pipeline (one per solve: the index of Pipeline::runs()) and the
// error of the snapshot it shows.
class ErrorTracker {
public:
    // A new reference (or none): everything measured is forgotten.
    void setReference(std::shared_ptr<const rad::Reference> reference);
    bool hasReference() const { return reference_ != nullptr; }

    // Measures the snapshots of solve `solve` (-1: unknown, nothing is done) that have no
    // point yet, each on its own mesh (Snapshot::mesh; `mesh` for one without), until
    // `budget_s` seconds are spent. True when none is left to measure.
    bool update(const rad::Mesh* mesh, long solve, const std::vector<std::shared_ptr<const rad::Snapshot>>& history,
                double budget_s);
    // The error of `snapshot` (measured once and kept while it is the one asked for; the last
    // snapshot update() measured costs nothing); null when there is no reference, no snapshot,
    // or the reference does not fit the mesh. `measure_new` false: the report kept so far,
    // even if of another snapshot (a running solve: a measure a frame would cost frames).
    const rad::ErrorReport* reportFor(const rad::Mesh* mesh, const std::shared_ptr<const rad::Snapshot>& snapshot,
                                      bool measure_new = true);

    // Every solve's points, by solve index, in iteration order.
    const std::map<long, std::vector<ErrorPoint>>& curves() const { return curves_; }
    long version() const { return version_; }
    // Why the last measure failed (the reference does not fit this mesh); empty when it did not.
    const std::string& message() const { return message_; }
    // Twice the reference's noise in the worst-surface measure (NaN before a measure): an error
    // below it cannot be told from zero.
    double noiseLevel() const { return noise_level_; }

private:
    bool measure(const rad::Mesh& mesh, const rad::Snapshot& snapshot, rad::ErrorReport& out);
    // rad::locateProbes of `mesh` and the reference, from the cache when the mesh is the same.
    const std::vector<long>& holdersOf(const rad::Mesh& mesh);

    struct Holders {
        std::uint64_t geometry = 0;  // geometryHash of the mesh they were found on
        std::vector<long> element;   // per probe
    };
    std::vector<Holders> holders_;  // the last few meshes measured (pipeline A's, a refining run's)

    std::shared_ptr<const rad::Reference> reference_;
    std::map<long, std::vector<ErrorPoint>> curves_;
    long version_ = 0;
    std::string message_;
    const rad::Mesh* failed_mesh_ = nullptr;  // the reference does not fit it: not tried again
    double noise_level_ = std::numeric_limits<double>::quiet_NaN();
    std::shared_ptr<const rad::Snapshot> report_snapshot_;
    const rad::Mesh* report_mesh_ = nullptr;
    rad::ErrorReport report_;
    bool report_valid_ = false;
};

// "worst surface 3.2% (short_block), mean 0.48%, probes 1.9%; reference noise 1.6%": the status
// line (`separator` between the worst surface and the rest: "\n" for two lines).
std::string errorLine(const rad::ErrorReport& report, const char* separator = ", ");

}  // namespace sandbox
