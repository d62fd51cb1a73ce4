// Loading plug-ins (core/plugin.h): dlopen, the interface version, the names it added.
#include "core/plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <set>

#include "core/display.h"
#include "core/errors.h"
#include "core/stages.h"

namespace rad {
namespace {

std::deque<LoadedPlugin>& store() {
    static std::deque<LoadedPlugin> plugins;  // a deque: pointers to its elements stay valid
    return plugins;
}

std::vector<LoadedPlugin>& ordered() {
    static std::vector<LoadedPlugin> copy;
    return copy;
}

// The names and refused duplicates of one stage's registry, before a plug-in is loaded. For a
// reload (`previous`: the plug-in's record so far) its own names of this stage become replaceable
// and their entries are kept, to be put back if the new version is refused.
//
// dlopen runs the plug-in's static initialisers, so its RAD_REGISTER_... lines add their kernels
// before its interface version can be asked; and that registration code is the plug-in's own
// (Registry::add is inline, compiled against the headers the plug-in was built with, perhaps
// another version's), so it cannot be told to wait. What the loader can do is put back what the
// load changed, from the program's side, before it says the plug-in is refused: undo().
template <class Interface>
struct Before {
    std::set<std::string> names;
    std::size_t refused = 0;
    std::vector<KernelEntry<Interface>> saved;  // the previous version's entries (a reload)
    explicit Before(const LoadedPlugin* previous = nullptr) {
        for (const std::string& n : registry<Interface>().names()) names.insert(n);
        refused = registry<Interface>().refusedDuplicates().size();
        if (!previous) return;
        std::vector<std::string> own;
        for (const auto& [stage, name] : previous->kernels)
            if (stage == Interface::kStage)
                if (const KernelEntry<Interface>* entry = registry<Interface>().find(name)) {
                    own.push_back(name);
                    saved.push_back(*entry);
                }
        registry<Interface>().setReplaceable(std::move(own));
    }
    ~Before() { registry<Interface>().setReplaceable({}); }
    Before(const Before&) = delete;
    Before& operator=(const Before&) = delete;
    // What the plug-in added or replaced (into `plugin`) and the names it tried to register twice.
    void collect(LoadedPlugin& plugin, std::vector<std::string>& duplicates) const {
        for (const std::string& n : registry<Interface>().names())
            if (!names.count(n)) plugin.kernels.emplace_back(Interface::kStage, n);
        for (const std::string& n : registry<Interface>().replaced()) plugin.kernels.emplace_back(Interface::kStage, n);
        const auto& refused_now = registry<Interface>().refusedDuplicates();
        for (std::size_t k = refused; k < refused_now.size(); ++k)
            duplicates.push_back(std::string(Interface::kStage) + " '" + refused_now[k] + "'");
    }
    // The plug-in was refused: the registry as it was before the load. The names it added go, the
    // previous version's entries (a reload) come back in place, its refused duplicates are forgotten.
    void undo() const {
        for (const std::string& n : registry<Interface>().names())
            if (!names.count(n)) registry<Interface>().remove(n);
        std::vector<std::string> own;
        for (const auto& e : saved) own.push_back(e.name);
        registry<Interface>().setReplaceable(own);
        for (const auto& e : saved) registry<Interface>().add(e);
        registry<Interface>().setReplaceable({});
        registry<Interface>().forgetRefusedAfter(refused);
    }
};

// A private copy of a plug-in's file to dlopen, under a name of its own (the dynamic loader
// maps one library per path): TMP/radiosity-plugins-PID/STEM.N.so. Removed once mapped.
std::string privateCopy(const std::string& file, const std::string& path) {
    namespace fs = std::filesystem;
    static int copies = 0;
    std::error_code error;
    const fs::path folder = fs::temp_directory_path(error) / ("radiosity-plugins-" + std::to_string(getpid()));
    fs::create_directories(folder, error);
    const fs::path copy = folder / (fs::path(path).stem().string() + "." + std::to_string(++copies) + ".so");
    fs::copy_file(path, copy, fs::copy_options::overwrite_existing, error);
    if (error) throw UserError(file + ": cannot copy the plug-in to " + copy.string() + " (" + error.message() + ")");
    return copy.string();
}

// dlopen plugin.mapped, check its interface version and collect what it registered. A reload
// (`previous`) replaces the previous version's entries, and puts them back when it is refused.
void openPlugin(LoadedPlugin& plugin, const LoadedPlugin* previous) {
    const std::string& file = plugin.file;
    const Before<Mesher> meshers(previous);
    const Before<FormFactorKernel> form_factors(previous);
    const Before<Solver> solvers(previous);
    const Before<Display> displays(previous);
    auto restore = [&] {
        meshers.undo();
        form_factors.undo();
        solvers.undo();
        displays.undo();
    };
    // RTLD_NOW: a symbol the program does not have is an error here, not a crash later.
    void* handle = dlopen(plugin.mapped.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (plugin.mapped != plugin.path) {
        std::error_code ignored;
        std::filesystem::remove(plugin.mapped, ignored);  // mapped (or refused): the copy is not needed
        std::filesystem::remove(std::filesystem::path(plugin.mapped).parent_path(), ignored);  // when empty
    }
    if (!handle) {
        const char* why = dlerror();
        const std::string reason = why ? why : "unknown error";
        restore();  // a library that failed in its initialisers may have registered some kernels
        throw UserError(file + ": cannot load the plug-in (" + reason +
                        "; was it built against this radiosity, and linked as a MODULE?)");
    }
    using AbiFunction = int (*)();
    dlerror();
    auto abi = reinterpret_cast<AbiFunction>(dlsym(handle, "rad_plugin_abi"));
    if (!abi) {
        restore();
        throw UserError(file + ": not a radiosity plug-in: it has no rad_plugin_abi() (add the line RAD_PLUGIN() "
                               "from core/plugin.h); this radiosity's plug-in interface is version " +
                        std::to_string(kPluginAbi));
    }
    plugin.abi = abi();
    if (plugin.abi != kPluginAbi) {
        restore();
        throw UserError(file + ": built for plug-in interface version " + std::to_string(plugin.abi) +
                        ", this radiosity has version " + std::to_string(kPluginAbi) +
                        "; rebuild the plug-in against this radiosity");
    }
    std::vector<std::string> duplicates;
    plugin.kernels.clear();
    meshers.collect(plugin, duplicates);
    form_factors.collect(plugin, duplicates);
    solvers.collect(plugin, duplicates);
    displays.collect(plugin, duplicates);
    if (!duplicates.empty()) {
        restore();
        std::string list;
        for (const std::string& d : duplicates) list += (list.empty() ? "" : ", ") + d;
        throw UserError(file + ": registers the " + list + " kernel" + (duplicates.size() > 1 ? "s" : "") +
                        ", a name that exists already; rename it in its RAD_REGISTER_... line");
    }
    if (plugin.kernels.empty() && !previous)
        throw UserError(file + ": registers no kernel (a plug-in needs a RAD_REGISTER_SOLVER, _MESHER, "
                               "_FORM_FACTORS or _DISPLAY line)");
}

const LoadedPlugin& load(const std::string& file, bool copy) {
    namespace fs = std::filesystem;
    std::error_code error;
    if (!fs::is_regular_file(file, error)) throw UserError(file + ": no such plug-in file (--plugin names a .so)");
    const std::string path = fs::absolute(file, error).lexically_normal().string();
    for (const LoadedPlugin& p : store())
        if (p.path == path) return p;  // loaded already (given twice, or through RADIOSITY_PLUGINS)
    LoadedPlugin plugin;
    plugin.file = file;
    plugin.path = path;
    plugin.mapped = copy ? privateCopy(file, path) : path;
    openPlugin(plugin, nullptr);
    store().push_back(plugin);
    ordered().push_back(plugin);
    return store().back();
}

}  // namespace

const LoadedPlugin& loadPlugin(const std::string& file) { return load(file, false); }

const LoadedPlugin& loadPluginCopy(const std::string& file) { return load(file, true); }

const LoadedPlugin& reloadPlugin(const std::string& file) {
    namespace fs = std::filesystem;
    std::error_code error;
    const std::string path = fs::absolute(file, error).lexically_normal().string();
    auto it = std::find_if(store().begin(), store().end(), [&](const LoadedPlugin& p) { return p.path == path; });
    if (it == store().end()) throw UserError(file + ": cannot reload a plug-in that was not loaded");
    if (!fs::is_regular_file(path, error)) throw UserError(file + ": the plug-in's file is gone; its kernels stay loaded");
    LoadedPlugin next = *it;
    next.version = it->version + 1;
    next.mapped = privateCopy(file, path);
    openPlugin(next, &*it);
    // The previous version's kernels that the new one does not register stay (their code is mapped).
    for (const auto& kernel : it->kernels)
        if (std::find(next.kernels.begin(), next.kernels.end(), kernel) == next.kernels.end()) next.kernels.push_back(kernel);
    *it = next;
    for (LoadedPlugin& p : ordered())
        if (p.path == path) p = next;
    return *it;
}

const std::vector<LoadedPlugin>& loadedPlugins() { return ordered(); }

const LoadedPlugin* pluginOf(const std::string& stage, const std::string& name) {
    for (const LoadedPlugin& p : store())
        for (const auto& [s, n] : p.kernels)
            if (s == stage && n == name) return &p;
    return nullptr;
}

int loadPluginsFromArguments(int argc, char** argv) {
    std::vector<std::string> files;
    if (const char* inherited = std::getenv(kPluginEnvironment)) {
        std::string list = inherited;
        std::size_t start = 0;
        while (start <= list.size()) {
            const std::size_t end = std::min(list.find(':', start), list.size());
            if (end > start) files.push_back(list.substr(start, end - start));
            start = end + 1;
        }
    }
    int out = 1;
    for (int i = 1; i < argc; ++i) {
        const char* arg = argv[i];
        if (std::strcmp(arg, "--plugin") == 0) {
            if (i + 1 >= argc) throw UserError("--plugin: needs a file (--plugin FILE.so)");
            files.push_back(argv[++i]);
        } else if (std::strncmp(arg, "--plugin=", 9) == 0) {
            files.push_back(arg + 9);
        } else {
            argv[out++] = argv[i];
        }
    }
    argv[out] = nullptr;
    std::string all;
    for (const std::string& f : files) {
        const LoadedPlugin& p = loadPlugin(f);
        if (all.find(p.path) == std::string::npos) all += (all.empty() ? "" : ":") + p.path;
    }
    if (!all.empty()) setenv(kPluginEnvironment, all.c_str(), 1);
    return out;
}

}  // namespace rad
