// The scene's reference and the error of every snapshot against it (accuracy.h).
#include "accuracy.h"

#include <algorithm>
#include <bit>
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

namespace {

// A 64-bit hash of what rad::locateProbes reads of a mesh: each element's surface, normal,
// centroid and vertex ids, and the points (FNV-1a's multiply and xor, a 64-bit word at a time).
std::uint64_t geometryHash(const rad::Mesh& mesh) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    auto mix = [&h](std::uint64_t word) { h = (h ^ word) * 0x100000001b3ull; };
    auto mixVector = [&mix](const rad::Vec3& v) {
        for (int c = 0; c < 3; ++c) mix(std::bit_cast<std::uint64_t>(double(v[c])));
    };
    mix(mesh.size());
    for (const rad::Element& e : mesh.elements) {
        mix(std::uint64_t(e.surface));
        mixVector(e.normal);
        mixVector(e.centroid);
        mix(e.vertex_ids.size());
        for (const auto id : e.vertex_ids) mix(std::uint64_t(id));
    }
    mix(mesh.points.size());
    for (const rad::Vec3& p : mesh.points) mixVector(p);
    return h;
}

}  // namespace

const std::vector<long>& ErrorTracker::holdersOf(const rad::Mesh& mesh) {
    const std::uint64_t geometry = geometryHash(mesh);
    for (const Holders& h : holders_)
        if (h.geometry == geometry) return h.element;
    constexpr std::size_t kKept = 4;
    if (holders_.size() >= kKept) holders_.erase(holders_.begin());  // the oldest
    holders_.push_back({geometry, rad::locateProbes(mesh, *reference_)});
    return holders_.back().element;
}

void ErrorTracker::setReference(std::shared_ptr<const rad::Reference> reference) {
    reference_ = std::move(reference);
    holders_.clear();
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
        out = rad::measureError(mesh, snapshot.radiosity, *reference_, holdersOf(mesh));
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
        curve.insert(at, {snapshot->iteration, snapshot->time_s, report.worstError(), report.facesMeasured(),
                          report.probe_smooth_l1});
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
    const std::string faces =
        r.facesMeasured() ? "worst face " + percent(r.face_max) + " (" + r.worst_face + ")" + separator : "";
    return faces + "worst surface " + percent(r.surface_max) + " (" + r.worst_surface + ")" + separator + "mean " +
           percent(r.surface_mean) +
           ", probes " + percent(r.probe_smooth_l1) + "; reference noise " + percent(r.noise_surface_max) +
           (r.surfaceMaxAtNoise() ? " (at the noise)" : "");
}

}  // namespace sandbox
