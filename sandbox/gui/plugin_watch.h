// A watched folder of plug-ins (issue 15, points 1 and 5): `--plugin-dir DIR` loads every .so in
// DIR at start and looks at the folder once a second. A new .so is loaded; a loaded one whose file
// changed (its size or time, the same at two looks in a row: a linker still writing it is not read
// half-written) is reloaded (rad::reloadPlugin: a new private copy is mapped and its kernels take
// the old ones' registry entries). Every file is loaded from a private copy (rad::loadPluginCopy),
// so a rebuild may overwrite it while the sandbox runs.
//
// The watch only finds the changes; the App stops the pipelines that use a kernel of the plug-in,
// calls reload(), and chooses their kernels again (Pipeline::cancelForReload, kernelsReloaded):
// the reloaded kernel takes its place, and when only the solver changed the mesh and the form
// factors are kept.
#pragma once

#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace sandbox {

class PluginWatch {
public:
    // Loads every .so in `folder` (in name order); throws rad::UserError "DIR: ..." when it is not
    // a folder, or the plug-in's one line when one is refused.
    explicit PluginWatch(std::string folder);

    struct Change {
        std::string file;  // the .so, as found in the folder
        bool loaded = false;  // new: loaded now (nothing to stop); else changed: reload() it
    };
    // At most once a second (else nothing): the files that are new (loaded already) or changed.
    std::vector<Change> poll();
    // Reloads a changed file; returns its kernels as (stage, name). UserError when it is refused
    // (its previous version stays), the message also kept for the panel.
    std::vector<std::pair<std::string, std::string>> reload(const std::string& file);
    // The kernels of a loaded file, (stage, name).
    std::vector<std::pair<std::string, std::string>> kernelsOf(const std::string& file) const;

    const std::string& folder() const { return folder_; }
    long reloads() const { return reloads_; }  // reloads that succeeded
    void draw() const;            // ImGui lines: the folder, each plug-in, its version, the last message
    nlohmann::json state() const; // for the state JSON

private:
    struct Seen {
        std::uintmax_t size = 0;
        std::filesystem::file_time_type time{};
        bool operator==(const Seen&) const = default;
    };
    struct File {
        Seen loaded;          // what was loaded
        Seen last;            // the last look
        int version = 0;      // rad::LoadedPlugin::version
        std::string error;    // the last refusal
    };
    static Seen look(const std::filesystem::path& file);
    std::string folder_;
    std::map<std::string, File> files_;  // by path
    std::chrono::steady_clock::time_point last_poll_{};
    std::string message_;
    long reloads_ = 0;
};

}  // namespace sandbox
