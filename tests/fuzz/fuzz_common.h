// Shared by the libFuzzer targets: a private temporary folder, writing a file, and the
// checks every outcome of rad::loadScene must pass. A rad::UserError whose message is
// one line naming the file is the expected failure; any other exception escapes and
// libFuzzer reports it as a crash (it aborts), as it does for ASan/UBSan findings.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "core/errors.h"
#include "core/types.h"
#include "scene/scene_loader.h"

namespace rad_fuzz {

// Prints why and aborts, so that libFuzzer saves the input as a crash.
[[noreturn]] inline void bug(const std::string& why) {
    std::fprintf(stderr, "fuzz invariant violated: %s\n", why.c_str());
    std::fflush(stderr);
    std::abort();
}

inline const std::string& tempDir() {
    static const std::string dir = [] {
        const char* base = std::getenv("TMPDIR");
        std::string pattern = std::string(base && *base ? base : "/tmp") + "/rad_fuzz_XXXXXX";
        if (!::mkdtemp(pattern.data())) bug("cannot create a temporary folder");
        return pattern;
    }();
    return dir;
}

inline void writeFile(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out) bug("cannot write " + path);
}

// Loads `path`; a UserError must be one line starting with a file name under the
// temporary folder (or the path itself); a loaded scene must be consistent.
inline void loadAndCheck(const std::string& path) {
    rad::Scene scene;
    try {
        scene = rad::loadScene(path);
    } catch (const rad::UserError& e) {
        const std::string message = e.what();
        if (message.find('\n') != std::string::npos || message.find('\r') != std::string::npos)
            bug("error message is not one line: " + message);
        if (message.empty() || message.find(": ") == std::string::npos)
            bug("error message names no file: " + message);
        return;
    }
    if (scene.polygons.empty()) bug("a scene without polygons loaded");
    for (const rad::InputPolygon& p : scene.polygons) {
        if (p.vertices.size() < 3) bug("a polygon with fewer than 3 vertices loaded");
        if (p.surface < 0 || p.surface >= int(scene.surfaces.size())) bug("polygon surface out of range");
        if (p.where.file.empty() || p.where.line <= 0) bug("polygon without file:line");
        for (const rad::Vec3& v : p.vertices)
            if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
                bug("a non-finite vertex loaded");
    }
    for (const rad::Surface& s : scene.surfaces)
        for (int c = 0; c < 3; ++c) {
            if (!(s.reflectance[c] >= 0.0 && s.reflectance[c] <= 1.0)) bug("reflectance outside [0, 1]: " + s.name);
            if (!(s.emitted_radiosity[c] >= 0.0) || !std::isfinite(s.emitted_radiosity[c]))
                bug("negative or non-finite emission: " + s.name);
        }
    for (const std::string& w : scene.warnings)
        if (w.find('\n') != std::string::npos) bug("warning is not one line: " + w);
}

}  // namespace rad_fuzz
