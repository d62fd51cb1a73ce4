// The watched plug-in folder (plugin_watch.h).
#include "plugin_watch.h"

#include <algorithm>

#include <imgui.h>

#include "core/errors.h"
#include "core/plugin.h"

namespace fs = std::filesystem;

namespace sandbox {

namespace {

std::vector<fs::path> pluginFiles(const fs::path& folder) {
    std::vector<fs::path> out;
    std::error_code error;
    for (const fs::directory_entry& e : fs::directory_iterator(folder, error))
        if (e.path().extension() == ".so" && e.is_regular_file(error)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace

PluginWatch::Seen PluginWatch::look(const fs::path& file) {
    std::error_code error;
    Seen seen;
    seen.size = fs::file_size(file, error);
    if (error) return {};
    seen.time = fs::last_write_time(file, error);
    return seen;
}

PluginWatch::PluginWatch(std::string folder) : folder_(std::move(folder)) {
    std::error_code error;
    if (!fs::is_directory(folder_, error)) throw rad::UserError(folder_ + ": --plugin-dir names no folder");
    for (const fs::path& file : pluginFiles(folder_)) {
        File f;
        f.loaded = f.last = look(file);
        f.version = rad::loadPluginCopy(file.string()).version;
        files_[file.string()] = f;
    }
    last_poll_ = std::chrono::steady_clock::now();
}

std::vector<PluginWatch::Change> PluginWatch::poll() {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_poll_ < std::chrono::seconds(1)) return {};
    last_poll_ = now;
    std::vector<Change> changes;
    for (const fs::path& path : pluginFiles(folder_)) {
        const std::string file = path.string();
        const Seen seen = look(path);
        auto it = files_.find(file);
        if (it == files_.end()) {
            // New: loaded once it holds still (a copy into the folder may be under way).
            File f;
            f.last = seen;
            f.version = -1;
            files_[file] = f;
            continue;
        }
        File& f = it->second;
        const bool still = seen == f.last && seen.size > 0;
        f.last = seen;
        if (!still || seen == f.loaded) continue;
        if (f.version < 0) {
            try {
                f.version = rad::loadPluginCopy(file).version;
                f.loaded = seen;
                f.error.clear();
                message_ = path.filename().string() + ": loaded";
                changes.push_back({file, true});
            } catch (const rad::UserError& e) {
                f.loaded = seen;  // not again until it changes
                f.error = e.what();
                message_ = e.what();
            }
        } else {
            changes.push_back({file, false});
        }
    }
    return changes;
}

std::vector<std::pair<std::string, std::string>> PluginWatch::reload(const std::string& file) {
    File& f = files_[file];
    f.loaded = f.last;  // tried: not again until it changes again
    try {
        const rad::LoadedPlugin& p = rad::reloadPlugin(file);
        f.version = p.version;
        f.error.clear();
        ++reloads_;
        message_ = fs::path(file).filename().string() + ": reloaded (version " + std::to_string(p.version) + ")";
        return p.kernels;
    } catch (const rad::UserError& e) {
        f.error = e.what();
        message_ = e.what();
        throw;
    }
}

std::vector<std::pair<std::string, std::string>> PluginWatch::kernelsOf(const std::string& file) const {
    const std::string path = fs::absolute(file).lexically_normal().string();
    for (const rad::LoadedPlugin& p : rad::loadedPlugins())
        if (p.path == path) return p.kernels;
    return {};
}

void PluginWatch::draw() const {
    ImGui::Text("watching %s (once a second)", folder_.c_str());
    for (const auto& [file, f] : files_) {
        std::string kernels;
        for (const auto& [stage, name] : kernelsOf(file)) kernels += (kernels.empty() ? "" : ", ") + stage + " " + name;
        ImGui::BulletText("%s: %s%s", fs::path(file).filename().string().c_str(),
                          f.version < 0 ? "not loaded" : ("version " + std::to_string(f.version)).c_str(),
                          kernels.empty() ? "" : (" (" + kernels + ")").c_str());
        if (!f.error.empty()) {
            ImGui::PushTextWrapPos(0);
            ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", f.error.c_str());
            ImGui::PopTextWrapPos();
        }
    }
    if (!message_.empty()) ImGui::TextDisabled("%s", message_.c_str());
}

nlohmann::json PluginWatch::state() const {
    nlohmann::json files = nlohmann::json::array();
    for (const auto& [file, f] : files_) {
        nlohmann::json kernels = nlohmann::json::array();
        for (const auto& [stage, name] : kernelsOf(file)) kernels.push_back(stage + ":" + name);
        files.push_back({{"file", file}, {"version", f.version}, {"kernels", kernels}, {"error", f.error}});
    }
    return {{"folder", folder_}, {"files", files}, {"reloads", reloads_}, {"message", message_}};
}

}  // namespace sandbox
