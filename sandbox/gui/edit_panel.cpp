// The live-edit panel: widgets over Pipeline::editSurface / moveSurface (edit_panel.h).
#include "edit_panel.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/errors.h"
#include "kernel_editor.h"

namespace sandbox {

namespace {

// The surfaces as the solve has them now (edits included), else as the scene file gave them.
const std::vector<rad::Surface>& currentSurfaces(const Pipeline& pipeline, std::shared_ptr<const rad::Mesh>& keep) {
    keep = pipeline.mesh();
    return keep && !keep->surfaces.empty() ? keep->surfaces : pipeline.scene().surfaces;
}

int surfaceNamed(const Pipeline& pipeline, const std::string& name) {
    std::shared_ptr<const rad::Mesh> keep;
    const std::vector<rad::Surface>& surfaces = currentSurfaces(pipeline, keep);
    std::string list;
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
        if (surfaces[s].name == name) return int(s);
        list += (s ? ", " : "") + surfaces[s].name;
    }
    throw rad::UserError("--then-edit: no surface '" + name + "' in " + pipeline.scene().path + "; its surfaces: " + list);
}

}  // namespace

ScriptedEdit parseScriptedEdit(const std::string& text) {
    const std::string usage = "--then-edit " + text + ": expected SURFACE:emission=r,g,b, SURFACE:reflectance=r,g,b or SURFACE:move=x,y,z";
    const std::size_t colon = text.find(':'), equals = text.find('=');
    if (colon == std::string::npos || colon == 0 || equals == std::string::npos || equals < colon) throw rad::UserError(usage);
    ScriptedEdit edit;
    edit.surface = text.substr(0, colon);
    const std::string key = text.substr(colon + 1, equals - colon - 1);
    std::istringstream in(text.substr(equals + 1));
    double v[3];
    char comma[2] = {0, 0};
    if (!(in >> v[0] >> comma[0] >> v[1] >> comma[1] >> v[2]) || comma[0] != ',' || comma[1] != ',') throw rad::UserError(usage);
    in >> std::ws;
    if (!in.eof()) throw rad::UserError(usage);
    for (double x : v)
        if (!std::isfinite(x)) throw rad::UserError(usage + " (finite numbers)");
    const rad::Vec3 value(v[0], v[1], v[2]);
    if (key == "emission") edit.emission = value;
    else if (key == "reflectance") edit.reflectance = value;
    else if (key == "move") edit.move = value;
    else throw rad::UserError(usage + " (unknown key '" + key + "')");
    return edit;
}

void applyScriptedEdit(Pipeline& pipeline, const ScriptedEdit& edit) {
    const int surface = surfaceNamed(pipeline, edit.surface);
    if (edit.emission || edit.reflectance) pipeline.editSurface(surface, edit.emission, edit.reflectance);
    if (edit.move) pipeline.moveSurface(surface, *edit.move);
}

std::string editTimingText(const Pipeline::EditTiming& t) {
    if (!t.any) return "";
    char buffer[512];
    const char* how = rad::continuationName(t.how);
    if (!t.done) {
        std::snprintf(buffer, sizeof buffer, "reconverging (%s): %ld iterations, %.2f s so far", how, t.iterations, t.seconds);
    } else if (t.cold_seconds >= 0) {
        std::snprintf(buffer, sizeof buffer,
                      "reconverged in %.2f s, %ld iterations (%s); a cold restart: %.2f s, %ld iterations "
                      "(measured on the last solve from B = E, before the edit: an estimate for the edited scene)",
                      t.seconds, t.iterations, how, t.cold_seconds, t.cold_iterations);
    } else {
        std::snprintf(buffer, sizeof buffer, "reconverged in %.2f s, %ld iterations (%s); no cold solve measured yet",
                      t.seconds, t.iterations, how);
    }
    return buffer;
}

void EditPanel::load(const rad::Surface& s) {
    for (int c = 0; c < 3; ++c) reflectance_[c] = float(s.reflectance[c]);
    const double brightest = std::max({s.emitted_radiosity.r, s.emitted_radiosity.g, s.emitted_radiosity.b});
    intensity_ = float(brightest);
    for (int c = 0; c < 3; ++c) emission_colour_[c] = brightest > 0 ? float(s.emitted_radiosity[c] / brightest) : 1.0f;
    for (float& o : offset_) o = 0.0f;
}

void EditPanel::draw(Pipeline& pipeline) {
    std::shared_ptr<const rad::Mesh> keep;
    const std::vector<rad::Surface>& surfaces = currentSurfaces(pipeline, keep);
    if (scene_ != pipeline.scenePtr().get()) {
        scene_ = pipeline.scenePtr().get();
        surface_ = -1;
        message_.clear();
    }
    if (surfaces.empty()) return;
    ImGui::TextWrapped("Change a surface while the solve runs or after it converged: the solution follows.");
    helpMarker("Shooting (southwell) shoots the difference (negative unshot radiosity where there is now less light); "
               "Jacobi and Gauss-Seidel start again from the current B; the other solvers restart from B = E. A move "
               "recomputes only the moved surface's rows of F and its column in the others'.");
    const std::string current = surface_ >= 0 && std::size_t(surface_) < surfaces.size() ? surfaces[std::size_t(surface_)].name : "(pick one)";
    if (ImGui::BeginCombo("surface", current.c_str())) {
        for (std::size_t s = 0; s < surfaces.size(); ++s) {
            const bool emits = surfaces[s].emitted_radiosity != rad::Rgb(0.0);
            const std::string label = surfaces[s].name + (emits ? "  (emitter)" : "");
            if (ImGui::Selectable(label.c_str(), int(s) == surface_)) {
                surface_ = int(s);
                load(surfaces[s]);
                message_.clear();
            }
        }
        ImGui::EndCombo();
    }
    if (!select_.empty()) {
        for (std::size_t s = 0; s < surfaces.size(); ++s)
            if (surfaces[s].name == select_) surface_ = int(s), load(surfaces[s]);
        select_.clear();
    }
    const std::string timing = editTimingText(pipeline.lastEdit());
    if (!timing.empty()) ImGui::TextWrapped("%s", timing.c_str());
    if (surface_ < 0 || std::size_t(surface_) >= surfaces.size()) return;
    auto attempt = [&](auto&& edit) {
        try {
            edit();
            message_.clear();
        } catch (const rad::UserError& e) {
            message_ = e.what();
        }
    };
    ImGui::ColorEdit3("reflectance rho", reflectance_, ImGuiColorEditFlags_Float);
    if (ImGui::IsItemDeactivatedAfterEdit())
        attempt([&] {
            const rad::Rgb rho(std::clamp(reflectance_[0], 0.f, 1.f), std::clamp(reflectance_[1], 0.f, 1.f),
                               std::clamp(reflectance_[2], 0.f, 1.f));
            pipeline.editSurface(surface_, std::nullopt, rho);
        });
    bool emission_changed = false;
    ImGui::ColorEdit3("emission colour", emission_colour_, ImGuiColorEditFlags_Float);
    emission_changed = ImGui::IsItemDeactivatedAfterEdit();
    ImGui::SliderFloat("intensity B_e (W/m^2)", &intensity_, 0.0f, 200.0f, "%.1f");
    emission_changed = emission_changed || ImGui::IsItemDeactivatedAfterEdit();
    helpMarker("B_e = intensity x colour, channel by channel (the brightest channel of the colour counts as 1).");
    if (emission_changed)
        attempt([&] {
            const rad::Rgb e = double(std::max(intensity_, 0.f)) *
                               rad::Rgb(std::clamp(emission_colour_[0], 0.f, 1.f), std::clamp(emission_colour_[1], 0.f, 1.f),
                                        std::clamp(emission_colour_[2], 0.f, 1.f));
            pipeline.editSurface(surface_, e, std::nullopt);
        });
    ImGui::InputFloat3("offset (x, y, z)", offset_, "%.3f");
    ImGui::SameLine();
    if (ImGui::Button("Move"))
        attempt([&] {
            pipeline.moveSurface(surface_, rad::Vec3(offset_[0], offset_[1], offset_[2]));
            for (float& o : offset_) o = 0.0f;
        });
    helpMarker("Moves the surface by this offset, in scene units (metres in the Cornell box). Meant for an emitter: a "
               "surface that blocks light between two others keeps the old visibility there until the form factors "
               "are recomputed.");
    if (!message_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", message_.c_str());
}

}  // namespace sandbox
