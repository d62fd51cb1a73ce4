// The final-gather view (lecture, section 7): the shown solution as the `final_gather` display
// kernel sees it (core/display.h: at each pixel's point, the emitters sampled with shadow rays
// plus the element solution gathered by hemisphere rays: one more bounce, point by point),
// from the scene view's camera, beside it. A coarse solution looks smooth and shadows sharp
// here where the scene view shows its elements.
//
// Rendered by rays (lessons/render.h's SceneRenderer, one ray per pixel) on a worker thread of
// its own, progressively: at 1/8, 1/4, 1/2 and the full size of the view, each level shown as a
// texture once complete. A new snapshot, camera, exposure or size restarts it (at most twice a
// second while they keep changing); the previous render is stopped first.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/driver.h"
#include "gl_util.h"
#include "scene_view.h"

namespace sandbox {

class FinalGatherView {
public:
    FinalGatherView() = default;
    ~FinalGatherView();
    FinalGatherView(const FinalGatherView&) = delete;
    FinalGatherView& operator=(const FinalGatherView&) = delete;

    // Follow the shown solution (call once a frame while the view is shown).
    void update(const std::shared_ptr<const rad::Snapshot>& snapshot, const std::shared_ptr<const rad::Mesh>& mesh,
                const rad::Camera& camera, const DisplaySettings& display);
    // The image into the current ImGui window, filling `size`.
    void draw(ImVec2 size);
    // Every level of the current request is rendered and shown.
    bool complete() const { return shown_level_ == kLevels - 1 && shown_request_ == request_; }
    bool ready() const { return texture_.id() != 0; }
    const Rect& rect() const { return rect_; }

private:
    static constexpr int kLevels = 4;
    void stop();
    void start();

    struct Request {
        std::shared_ptr<const rad::Snapshot> snapshot;
        std::shared_ptr<const rad::Mesh> mesh;
        rad::Camera camera;
        DisplaySettings display;
        int width = 0, height = 0;
    };
    static bool same(const Request& a, const Request& b);

    Request wanted_, running_;
    long request_ = 0;          // bumps with each render started
    std::chrono::steady_clock::time_point started_{};
    std::thread worker_;
    std::atomic<bool> stop_{false};
    std::atomic<double> progress_{0.0};  // of the level being rendered
    std::string error_;

    std::mutex mutex_;  // guards the finished image below
    Image finished_;
    int finished_level_ = -1;
    long finished_request_ = -1;

    Texture texture_;
    int shown_level_ = -1;
    long shown_request_ = -1;
    Rect rect_{0, 0, 0, 0};
    int view_w_ = 320, view_h_ = 240;
};

}  // namespace sandbox
