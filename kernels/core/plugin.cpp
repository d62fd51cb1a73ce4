// Loading plug-ins (core/plugin.h): dlopen, the interface version, the names it added.
#include "core/plugin.h"

#include <dlfcn.h>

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

// The names and refused duplicates of one stage's registry, before a plug-in is loaded.
template <class Interface>
struct Before {
    std::set<std::string> names;
    std::size_t refused = 0;
    Before() {
        for (const std::string& n : registry<Interface>().names()) names.insert(n);
        refused = registry<Interface>().refusedDuplicates().size();
    }
    // What the plug-in added (into `plugin`) and the names it tried to register twice.
    void collect(LoadedPlugin& plugin, std::vector<std::string>& duplicates) const {
        for (const std::string& n : registry<Interface>().names())
            if (!names.count(n)) plugin.kernels.emplace_back(Interface::kStage, n);
        const auto& refused_now = registry<Interface>().refusedDuplicates();
        for (std::size_t k = refused; k < refused_now.size(); ++k)
            duplicates.push_back(std::string(Interface::kStage) + " '" + refused_now[k] + "'");
    }
};

}  // namespace

const LoadedPlugin& loadPlugin(const std::string& file) {
    namespace fs = std::filesystem;
    std::error_code error;
    if (!fs::is_regular_file(file, error)) throw UserError(file + ": no such plug-in file (--plugin names a .so)");
    const std::string path = fs::absolute(file, error).lexically_normal().string();
    for (const LoadedPlugin& p : store())
        if (p.path == path) return p;  // loaded already (given twice, or through RADIOSITY_PLUGINS)

    const Before<Mesher> meshers;
    const Before<FormFactorKernel> form_factors;
    const Before<Solver> solvers;
    const Before<Display> displays;
    // RTLD_NOW: a symbol the program does not have is an error here, not a crash later.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* why = dlerror();
        throw UserError(file + ": cannot load the plug-in (" + std::string(why ? why : "unknown error") +
                        "; was it built against this radiosity, and linked as a MODULE?)");
    }
    LoadedPlugin plugin;
    plugin.file = file;
    plugin.path = path;
    using AbiFunction = int (*)();
    dlerror();
    auto abi = reinterpret_cast<AbiFunction>(dlsym(handle, "rad_plugin_abi"));
    if (!abi)
        throw UserError(file + ": not a radiosity plug-in: it has no rad_plugin_abi() (add the line RAD_PLUGIN() "
                               "from core/plugin.h); this radiosity's plug-in interface is version " +
                        std::to_string(kPluginAbi));
    plugin.abi = abi();
    if (plugin.abi != kPluginAbi)
        throw UserError(file + ": built for plug-in interface version " + std::to_string(plugin.abi) +
                        ", this radiosity has version " + std::to_string(kPluginAbi) +
                        "; rebuild the plug-in against this radiosity");
    std::vector<std::string> duplicates;
    meshers.collect(plugin, duplicates);
    form_factors.collect(plugin, duplicates);
    solvers.collect(plugin, duplicates);
    displays.collect(plugin, duplicates);
    if (!duplicates.empty()) {
        std::string list;
        for (const std::string& d : duplicates) list += (list.empty() ? "" : ", ") + d;
        throw UserError(file + ": registers the " + list + " kernel" + (duplicates.size() > 1 ? "s" : "") +
                        ", a name that exists already; rename it in its RAD_REGISTER_... line");
    }
    if (plugin.kernels.empty())
        throw UserError(file + ": registers no kernel (a plug-in needs a RAD_REGISTER_SOLVER, _MESHER, "
                               "_FORM_FACTORS or _DISPLAY line)");
    store().push_back(plugin);
    ordered().push_back(plugin);
    return store().back();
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
