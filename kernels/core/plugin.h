// Kernels built outside the tree as plug-ins: a shared library (a CMake MODULE built against
// `find_package(radiosity)`, see cmake/radiosityConfig.cmake.in) whose one-line registrations
// (RAD_REGISTER_SOLVER, ...) add its kernels to the program's registries when it is loaded.
//
// How the registries are shared: the programs are linked with their symbols exported
// (ENABLE_EXPORTS), and a plug-in is built against the headers only, so its references to
// Registry<T>::instance() and to the kernels' support functions (solvers/solver_support.h)
// resolve to the program's one copy. A plug-in states the interface version it was compiled
// against with one line, RAD_PLUGIN(), and is refused when that is not the program's.
//
//     #include "core/plugin.h"
//     RAD_PLUGIN()
//     RAD_REGISTER_SOLVER(MyJacobi, "my_jacobi", "...", rad::gatheringSolverParams())
#pragma once

#include <map>
#include <string>
#include <vector>

namespace rad {

// The version of the stage interfaces (core/stages.h, core/display.h, core/types.h, the
// registry and the solver support functions). Bump it when any of them changes in a way that
// breaks a compiled plug-in: a virtual function added or removed, a member of Mesh, Element,
// SolverState or RadiositySystem added or moved, a support function's signature changed.
// 2: SolverState::mesh and Solver::statistics() (hierarchical solvers, 2026-12-16).
// 3: Solver::checkFits. 4: OcclusionUse traits (FormFactorTraits, SolverTraits::occlusion),
// RadiositySystem::occlusion, RunContext::occlusion an OcclusionAnalysis (issue 28).
inline constexpr int kPluginAbi = 4;

// What a loaded plug-in added.
struct LoadedPlugin {
    std::string file;   // as given on the command line
    std::string path;   // absolute
    int abi = 0;
    std::vector<std::pair<std::string, std::string>> kernels;  // (stage, name), e.g. ("solver", "my_jacobi")
    std::string mapped;  // the file dlopen mapped: `path`, or a private copy (loadPluginCopy, reloadPlugin)
    int version = 1;     // 1 when first loaded, one more at each reloadPlugin
};

// Loads a plug-in; throws UserError with one line naming the file when it cannot be opened,
// has no rad_plugin_abi() (no RAD_PLUGIN() line), was built for another interface version,
// or registers a kernel name that exists. The kernels it registers stay registered; a refused
// plug-in leaves every registry as it was (what its static initialisers registered is undone).
const LoadedPlugin& loadPlugin(const std::string& file);

// The same, but dlopen maps a private copy of the file (in the temporary folder), so that the
// file itself may be rebuilt or overwritten while the program runs (a mapped library must not be
// written to) and reloaded with reloadPlugin. A file loaded already is not loaded again.
const LoadedPlugin& loadPluginCopy(const std::string& file);

// Loads the file of a loaded plug-in again, from a new private copy (the same path cannot be
// dlopened twice): the kernels it registers replace those of its previous version in their
// registries, in place (a KernelEntry pointer held elsewhere reads the new kernel), names new to
// it are added, and a name that another kernel has is refused as loadPlugin refuses it. The old
// library stays mapped (kernels made from it may still live). UserError, one line naming the file,
// when it was not loaded or the new version is refused; the previous version's entries are then
// put back. Not while a kernel of it runs (cancel the runs first). Returns the updated record.
const LoadedPlugin& reloadPlugin(const std::string& file);

// Every plug-in loaded so far, in order.
const std::vector<LoadedPlugin>& loadedPlugins();

// The plug-in (its file as given) that registered kernel `name` of stage `stage` (Interface::kStage),
// or null for a kernel compiled into the program.
const LoadedPlugin* pluginOf(const std::string& stage, const std::string& name);

// The environment variable that carries the plug-ins to child processes (`radiosity study`
// runs `radiosity solve` per configuration): absolute paths separated by ':'.
inline constexpr const char* kPluginEnvironment = "RADIOSITY_PLUGINS";

// Removes every `--plugin FILE` and `--plugin=FILE` from argv (anywhere: before or after the
// subcommand), loads the plug-ins named in RADIOSITY_PLUGINS and then those, and sets
// RADIOSITY_PLUGINS to all of them for child processes. Returns the new argc.
int loadPluginsFromArguments(int argc, char** argv);

}  // namespace rad

// The line every plug-in has once: the interface version it was compiled against.
#define RAD_PLUGIN()                                                                          \
    extern "C" __attribute__((visibility("default"))) int rad_plugin_abi() { return ::rad::kPluginAbi; }
