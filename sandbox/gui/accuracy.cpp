// The scene's reference and the error of every snapshot against it (accuracy.h).
#include "accuracy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/errors.h"

namespace fs = std::filesystem;

namespace sandbox {

SceneReference SceneReference::load(const rad::Scene& scene, const fs::path& path_override) {
    SceneReference out;
    out.path = path_override.empty() ? rad::defaultReferencePath(scene) : path_override;
    std::error_code error;
    out.file_exists = fs::is_regular_file(out.path, error);
    if (!out.file_exists) {
        out.status = path_override.empty()
                         ? "no true error: no " + out.path.filename().string() +
                               " beside the scene (make one with `radiosity reference SCENE --out " +
                               out.path.string() + "`)"
                         : "no true error: " + out.path.string() + ": no such file";
        return out;
    }
    out.modified = fs::last_write_time(out.path, error);
    try {
        auto reference = std::make_shared<rad::Reference>(rad::readReference(out.path));
        const std::string hash = rad::hashScene(scene);
        if (reference->scene_hash != hash) {
            out.status = "no true error: " + out.path.filename().string() +
                         " is the reference of another version of the scene (its hash " + reference->scene_hash +
                         ", the scene's " + hash + "); not used: compute it again with `radiosity reference`";
            return out;
        }
        // "path tracing (next-event estimation, ...)" -> "path tracing": the line stays short.
        std::string method = reference->method.substr(0, reference->method.find(" ("));
        out.status = "reference: " + out.path.filename().string() + " (" + method + ", " +
                     std::to_string(reference->probes.size()) + " probes)";
        out.reference = std::move(reference);
    } catch (const rad::UserError& e) {
        out.status = std::string("no true error: ") + e.what();
    }
    return out;
}

bool SceneReference::changedOnDisk() const {
    std::error_code error;
    const bool exists = fs::is_regular_file(path, error);
    if (exists != file_exists) return true;
    return exists && fs::last_write_time(path, error) != modified;
}

void ErrorTracker::setReference(std::shared_ptr<const rad::Reference> reference) {
    reference_ = std::move(reference);
    curves_.clear();
    message_.clear();
    failed_mesh_ = nullptr;
    noise_level_ = std::numeric_limits<double>::quiet_NaN();
    report_snapshot_.reset();
    report_mesh_ = nullptr;
    report_valid_ = false;
    ++version_;
}

bool ErrorTracker::measure(const rad::Mesh& mesh, const rad::Snapshot& snapshot, rad::ErrorReport& out) {
    if (!reference_ || &mesh == failed_mesh_ || snapshot.radiosity.size() != mesh.size()) return false;
    try {
        out = rad::measureError(mesh, snapshot.radiosity, *reference_);
    } catch (const rad::UserError& e) {
        // The reference does not fit this mesh (other surfaces): say so once, do not retry it.
        message_ = std::string("no true error: ") + e.what();
        failed_mesh_ = &mesh;
        return false;
    }
    message_.clear();
    noise_level_ = 2.0 * out.noise_surface_max;
    return true;
}

bool ErrorTracker::update(const rad::Mesh* mesh, long solve,
                          const std::vector<std::shared_ptr<const rad::Snapshot>>& history, double budget_s) {
    if (!reference_ || !mesh || solve < 0 || mesh == failed_mesh_) return true;
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    std::vector<ErrorPoint>& curve = curves_[solve];
    bool done = true;
    for (const auto& snapshot : history) {
        auto at = std::lower_bound(curve.begin(), curve.end(), snapshot->iteration,
                                   [](const ErrorPoint& p, long iteration) { return p.iteration < iteration; });
        if (at != curve.end() && at->iteration == snapshot->iteration) continue;  // measured
        if (std::chrono::duration<double>(Clock::now() - start).count() > budget_s) {
            done = false;  // the rest next frame
            break;
        }
        rad::ErrorReport report;
        // Each snapshot against its own mesh (a refining mesher's run has several).
        const rad::Mesh& of = snapshot->mesh ? *snapshot->mesh : *mesh;
        if (!measure(of, *snapshot, report)) {
            if (&of != mesh) continue;  // that older mesh does not fit: the others may
            return true;
        }
        curve.insert(at, {snapshot->iteration, snapshot->time_s, report.surface_max, report.probe_smooth_l1});
        ++version_;
        if (snapshot == history.back()) {
            // Kept for reportFor(): the newest snapshot is the one a following view shows.
            report_ = std::move(report);
            report_snapshot_ = snapshot;
            report_mesh_ = &of;
            report_valid_ = true;
        }
    }
    return done;
}

const rad::ErrorReport* ErrorTracker::reportFor(const rad::Mesh* mesh,
                                                const std::shared_ptr<const rad::Snapshot>& snapshot, bool measure_new) {
    if (!reference_ || !mesh || !snapshot) return nullptr;
    if (mesh != report_mesh_) report_valid_ = false;  // of another mesh: no use, even as a stale value
    if ((snapshot != report_snapshot_ || mesh != report_mesh_) && (measure_new || !report_valid_)) {
        report_snapshot_ = snapshot;
        report_mesh_ = mesh;
        report_valid_ = measure(*mesh, *snapshot, report_);
    }
    return report_valid_ ? &report_ : nullptr;
}

std::string errorLine(const rad::ErrorReport& r, const char* separator) {
    auto percent = [](double v) {
        char text[32];
        std::snprintf(text, sizeof text, v < 0.0995 ? "%.2g%%" : "%.3g%%", 100.0 * v);
        return std::string(text);
    };
    return "worst surface " + percent(r.surface_max) + " (" + r.worst_surface + ")" + separator + "mean " +
           percent(r.surface_mean) +
           ", probes " + percent(r.probe_smooth_l1) + "; reference noise " + percent(r.noise_surface_max) +
           (r.surfaceMaxAtNoise() ? " (at the noise)" : "");
}

}  // namespace sandbox
