// The fourth stage: display (reconstruction, lecture section 7). A radiosity solution is one
// value per element; what an eye or a probe sees at a point x of the scene is a function
// B(x) that the display kernel reconstructs from it:
//   flat          B(x) = B_i of the element i holding x (the solution as it is);
//   gouraud       the element values averaged at the vertices (area-weighted, within a
//                 surface), interpolated inside the element (today's Gouraud display);
//   final_gather  B(x) = E(x) + rho(x) (direct light sampled from the emitters + the coarse
//                 solution gathered by hemisphere rays): one more bounce, point by point.
// Each kernel is one file under kernels/display/, registered with one line
// (RAD_REGISTER_DISPLAY); its parameters are data like every kernel's.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/context.h"
#include "core/params.h"
#include "core/registry.h"
#include "core/types.h"

namespace rad {

class Display {
public:
    static constexpr const char* kStage = "display";
    static constexpr const char* kReference = "gouraud";
    virtual ~Display() = default;
    // Takes the solution (mesh + B per element) and builds what radiosityAt() needs (vertex
    // values, a ray-tracing scene). The mesh and B must outlive the kernel.
    virtual void prepare(const Mesh& mesh, const std::vector<Rgb>& radiosity, const RunContext& context) = 0;
    // The radiosity seen at `point` on the front of element `element` (W/m^2). Thread-safe
    // after prepare(). A random kernel draws its numbers from (the context's seed,
    // sample_key) alone, so the same key gives the same value on any thread.
    virtual Rgb radiosityAt(long element, const Vec3& point, std::uint64_t sample_key) const = 0;
    // Statistics (e.g. rays traced so far) for a report.
    virtual nlohmann::json statistics() const { return nlohmann::json::object(); }
};

// A display kernel chosen by "NAME" or "NAME:key=value,...": its registry entry and checked
// parameters (the displays are not run by the driver, so they have their own chooser).
struct DisplayChoice {
    const KernelEntry<Display>* entry = nullptr;
    Params params;
    std::unique_ptr<Display> create() const { return entry->create(params); }
};

// Throws UserError prefixed by `context` (e.g. "--display") for an unknown name or key.
inline DisplayChoice chooseDisplay(const std::string& text, const std::string& context) {
    KernelChoice choice;
    try {
        choice = parseKernelChoice(text);
    } catch (const UserError& e) {
        throw UserError(context + ": " + e.what());
    }
    DisplayChoice out;
    out.entry = &registry<Display>().get(choice.name, context);
    out.params = resolveParams(out.entry->params, choice, context);
    return out;
}

}  // namespace rad

#define RAD_REGISTER_DISPLAY(Class, Name, Summary, ...) \
    RAD_REGISTER_KERNEL_(::rad::Display, Class, Name, Summary, __VA_ARGS__)
