// What the sandbox application's files (app.cpp, app_panels.cpp, app_accuracy.cpp,
// app_lessons.cpp, app_script.cpp, app_export.cpp) share: small helpers of the App class.
// Only those files include it.
#pragma once

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/driver.h"
#include "vtk_view.h"  // Rect

namespace sandbox::app_detail {

using Clock = std::chrono::steady_clock;

constexpr const char* kDefaultMesher = rad::DefaultKernels::mesher;
constexpr const char* kDefaultFormFactors = rad::DefaultKernels::form_factors;
constexpr const char* kDefaultSolver = rad::DefaultKernels::solver;

// The kernel a command line gave, else the scene file's, else the default.
inline std::string pick(const std::string& given, const std::optional<std::string>& from_scene, const char* fallback) {
    if (!given.empty()) return given;
    if (from_scene) return *from_scene;
    return fallback;
}

inline std::string megabytes(double bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f MB", bytes / 1e6);
    return text;
}

// The snapshot with the largest iteration <= `iteration` (the first one if none).
inline std::shared_ptr<const rad::Snapshot> atIteration(const std::vector<std::shared_ptr<const rad::Snapshot>>& history,
                                                        long iteration) {
    std::shared_ptr<const rad::Snapshot> best;
    for (const auto& s : history)
        if (s->iteration <= iteration) best = s;
    return best ? best : (history.empty() ? nullptr : history.front());
}

inline nlohmann::json rectJson(const Rect& r) { return {r[0], r[1], r[2], r[3]}; }

}  // namespace sandbox::app_detail
