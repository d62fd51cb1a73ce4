// The live-edit panel (issue 11, point 5; the lecture's conclusion, Lightsprint): change a
// surface's reflectance or emission, or move it, while the solve runs or after it converged,
// and watch the solution follow. The edits go to Pipeline::editSurface / moveSurface
// (rad::Driver's live edits: shooting solvers shoot the difference, gathering solvers start
// again from the current B, the others restart), so the panel only holds the widgets:
//
//   - the surfaces of the scene, one to pick (emitters marked);
//   - a colour picker for rho (each channel in [0, 1]);
//   - the emission as a colour (its hue, the brightest channel 1) and an intensity slider
//     (W/m^2 of the brightest channel): B_e = intensity * colour;
//   - a numeric offset (x, y, z) and "Move" (meant for an emitter: the form factors it touches
//     are recomputed, its own rows and its column of the others');
//   - "reconverged in X s (a cold restart: Y s)", X measured from the edit to the tolerance,
//     Y the last full solve from B = E on this pipeline (measured before the edit, so for the
//     edited scene an estimate: the panel says so).
//
// A change is sent when the widget is released, so that one drag makes one edit.
// Scripted: parseScriptedEdit() reads --then-edit SURFACE:emission=r,g,b (or reflectance=r,g,b,
// move=x,y,z), applied by the app after the first solve.
#pragma once

#include <optional>
#include <string>

#include "pipeline.h"

namespace sandbox {

struct ScriptedEdit {
    std::string surface;
    std::optional<rad::Rgb> emission, reflectance;
    std::optional<rad::Vec3> move;
};
// "SURFACE:emission=r,g,b" | "SURFACE:reflectance=r,g,b" | "SURFACE:move=x,y,z"; rad::UserError
// naming --then-edit and what is wrong.
ScriptedEdit parseScriptedEdit(const std::string& text);
// Applies it to the pipeline (the surface looked up by name; UserError if there is none): the
// emission and reflectance, then the move. Also the lesson panel's {"edit": ...} actions.
void applyScriptedEdit(Pipeline& pipeline, const ScriptedEdit& edit);
// "reconverged in X s (a cold restart: Y s, measured ...)" or "reconverging: ..." ("" before any edit).
std::string editTimingText(const Pipeline::EditTiming& timing);

class EditPanel {
public:
    // Draws the panel's widgets (inside a window the app opened) for this pipeline.
    void draw(Pipeline& pipeline);
    // Shows this surface's widgets at the next draw (the scripted edits show the last one edited).
    void select(const std::string& surface) { select_ = surface; }

private:
    void load(const rad::Surface& surface);

    int surface_ = -1;        // the picked surface (index of the scene's surfaces)
    const void* scene_ = nullptr;  // the scene the widgets were loaded from
    float reflectance_[3] = {0, 0, 0};
    float emission_colour_[3] = {1, 1, 1};
    float intensity_ = 0;     // W/m^2 of the brightest channel
    float offset_[3] = {0, 0, 0};
    std::string message_;     // the last edit's error
    std::string select_;      // a surface to pick at the next draw
};

}  // namespace sandbox
