// VTK views rendered into framebuffer objects and shown as ImGui images.
#include "vtk_view.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <vtkCamera.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>

namespace sandbox {

VtkView::VtkView() {
    window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
    // Share the GLFW context that is current now; render into VTK's own framebuffer and
    // blit the result into whatever framebuffer is bound when Render() runs (ours).
    window_->InitializeFromCurrentContext();
    window_->SetIsCurrent(true);
    window_->SetFrameBlitModeToBlitToCurrent();
    window_->SetMultiSamples(0);  // llvmpipe: multisampling costs more than it shows
    window_->SetSize(64, 64);
}

VtkView::~VtkView() = default;

void VtkView::renderNow() {
    const auto start = std::chrono::steady_clock::now();
    prepareRender();
    GLint previous = 0;
    glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous);
    window_->SetSize(fbo_.width(), fbo_.height());
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    glViewport(0, 0, fbo_.width(), fbo_.height());
    glDisable(GL_SCISSOR_TEST);  // ImGui leaves it on; VTK's clear would be clipped
    window_->GetState()->Reset();  // VTK's cache of GL state must match the shared context
    window_->Render();
    glBindFramebuffer(GL_FRAMEBUFFER, GLuint(previous));
    if (vtkCamera* cam = camera()) rendered_camera_mtime_ = cam->GetMTime();
    dirty_ = false;
    ++renders_;
    last_render_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Image VtkView::capture() {
    if (fbo_.width() <= 1) fbo_.resize(800, 600);
    renderNow();
    return fbo_.read();
}

Image VtkView::captureAt(int width, int height) {
    fbo_.resize(std::max(1, width), std::max(1, height));
    renderNow();
    Image image = fbo_.read();
    dirty_ = true;
    return image;
}

void VtkView::orbit(const ImVec2& delta, float wheel, bool dolly_drag) {
    vtkCamera* cam = camera();
    if (!cam) return;
    if (delta.x != 0 || delta.y != 0) {
        if (dolly_drag) {
            cam->Dolly(std::pow(1.01, double(-delta.y)));
        } else {
            cam->Azimuth(-0.3 * delta.x);  // degrees per pixel
            cam->Elevation(0.3 * delta.y);
            cam->OrthogonalizeViewUp();
        }
    }
    if (wheel != 0) cam->Dolly(std::pow(1.1, double(wheel)));
    if (vtkRenderer* r = mainRenderer()) r->ResetCameraClippingRange();
}

bool VtkView::show(ImVec2 size, bool orbit_enabled) {
    const int w = std::max(1, int(size.x)), h = std::max(1, int(size.y));
    if (w != fbo_.width() || h != fbo_.height()) {
        fbo_.resize(w, h);
        dirty_ = true;
    }
    vtkCamera* cam = camera();
    if (cam && cam->GetMTime() != rendered_camera_mtime_) dirty_ = true;
    if (dirty_) renderNow();

    // The image is opaque (background alpha 1): drawn without blending, which would read
    // every pixel under it back first (on llvmpipe, CPU work on a third of the window a frame).
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddCallback([](const ImDrawList*, const ImDrawCmd*) { glDisable(GL_BLEND); }, nullptr);
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(fbo_.texture())), ImVec2(float(w), float(h)),
                 ImVec2(0, 1), ImVec2(1, 0));
    draw->AddCallback(ImDrawCallback_ResetRenderState, nullptr);  // ImGui's own state again (blending on)
    const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
    rect_ = {lo.x * scale.x, lo.y * scale.y, hi.x * scale.x, hi.y * scale.y};

    // Mouse: a press on the image starts a drag; a release with little movement is a click.
    bool clicked = false;
    const ImGuiIO& io = ImGui::GetIO();
    const bool hovered = ImGui::IsItemHovered();
    // The frame of the press does not move the camera: its MouseDelta is the motion *before*
    // the press (a quick move then a click within one frame would otherwise orbit, and the
    // click would not count as one; the gui mouse test caught it on a loaded machine).
    const bool pressed_now = hovered && (ImGui::IsMouseClicked(0) || ImGui::IsMouseClicked(1));
    if (pressed_now) {
        dragging_ = true;
        drag_distance_ = 0;
    }
    if (dragging_) {
        const bool left = ImGui::IsMouseDown(0), right = ImGui::IsMouseDown(1);
        if (left || right) {
            if (!pressed_now) {
                drag_distance_ += std::fabs(io.MouseDelta.x) + std::fabs(io.MouseDelta.y);
                if (orbit_enabled && drag_distance_ > 3) orbit(io.MouseDelta, 0, right);
            }
        } else {
            dragging_ = false;
            if (drag_distance_ <= 3 && ImGui::IsMouseReleased(0) && hovered) {
                click_ = {double(io.MousePos.x - lo.x), double(hi.y - io.MousePos.y)};
                clicked = true;
            }
        }
    }
    if (hovered && orbit_enabled && io.MouseWheel != 0) orbit(ImVec2(0, 0), io.MouseWheel, false);
    return clicked;
}

}  // namespace sandbox
