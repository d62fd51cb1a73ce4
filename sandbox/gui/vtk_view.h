// A VTK view inside Dear ImGui: a vtkGenericOpenGLRenderWindow that shares the GLFW
// window's OpenGL context renders into our own framebuffer object, and ImGui shows its
// colour texture with ImGui::Image (see /work/shared/STACK.md for what makes this work:
// InitializeFromCurrentContext, SetIsCurrent, BlitToCurrent, background alpha 1, no
// scissor test).
//
// A view renders only when its content changed (markDirty, a camera move, a resize), so
// an idle sandbox costs ImGui's frame and no VTK work. Mouse input over the image orbits
// the camera (left drag), dollies (wheel, right drag) and reports clicks for picking.
#pragma once

#include <array>
#include <string>

#include <imgui.h>
#include <vtkNew.h>
#include <vtkSmartPointer.h>

#include "gl_util.h"

#include <vtkCamera.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>

namespace sandbox {

// Where an image item ended up in the window, in framebuffer pixels (x0, y0, x1, y1).
using Rect = std::array<float, 4>;

class VtkView {
public:
    VtkView();
    virtual ~VtkView();
    VtkView(const VtkView&) = delete;
    VtkView& operator=(const VtkView&) = delete;

    vtkGenericOpenGLRenderWindow* window() const { return window_; }
    void markDirty() { dirty_ = true; }

    // Renders if needed at `size` and shows the image. Returns true if it was clicked
    // (press and release without a drag); clickPosition() then says where, in VTK display
    // coordinates (origin at the bottom left).
    bool show(ImVec2 size, bool orbit = true);
    std::array<double, 2> clickPosition() const { return click_; }
    const Rect& rect() const { return rect_; }
    bool visible() const { return visible_; }
    void setVisible(bool v) { visible_ = v; }

    // Forces a render now at the current size and reads it back.
    Image capture();
    // Renders now at width x height and reads it back (the next show() goes back to the
    // size it is shown at).
    Image captureAt(int width, int height);
    // Renders now (after content changes that must show in a capture).
    void renderNow();
    int width() const { return fbo_.width(); }
    int height() const { return fbo_.height(); }
    double lastRenderSeconds() const { return last_render_s_; }
    long renders() const { return renders_; }

protected:
    // The camera that mouse input moves (null: no orbit).
    virtual vtkCamera* camera() { return nullptr; }
    virtual vtkRenderer* mainRenderer() { return nullptr; }
    // Called right before a render (update pipelines, captions).
    virtual void prepareRender() {}

    vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;

private:
    void orbit(const ImVec2& delta, float wheel, bool dolly_drag);

    Framebuffer fbo_;
    bool dirty_ = true;
    bool visible_ = true;
    unsigned long rendered_camera_mtime_ = 0;
    bool dragging_ = false;
    float drag_distance_ = 0;
    std::array<double, 2> click_{0, 0};
    Rect rect_{0, 0, 0, 0};
    double last_render_s_ = 0;
    long renders_ = 0;
};

}  // namespace sandbox
