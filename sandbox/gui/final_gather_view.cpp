// The final-gather view: the display kernel `final_gather` rendered by rays on a worker thread.
#include "final_gather_view.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include <imgui.h>

#include "core/display.h"
#include "lessons/render.h"

namespace sandbox {

namespace {

using Clock = std::chrono::steady_clock;

// Thrown from inside the renderer's parallel loop to abandon a render (a newer one is wanted).
struct Stopped : std::exception {
    const char* what() const noexcept override { return "stopped"; }
};

// The largest size rendered: a wider slot is shown scaled up (rays cost ~80 per pixel).
constexpr int kMaxWidth = 480;

}  // namespace

FinalGatherView::~FinalGatherView() { stop(); }

void FinalGatherView::stop() {
    if (!worker_.joinable()) return;
    stop_ = true;
    worker_.join();
    stop_ = false;
}

bool FinalGatherView::same(const Request& a, const Request& b) {
    auto eq = [](const rad::Vec3& x, const rad::Vec3& y) { return x == y; };
    return a.snapshot == b.snapshot && a.mesh == b.mesh && eq(a.camera.position, b.camera.position) &&
           eq(a.camera.look_at, b.camera.look_at) && eq(a.camera.up, b.camera.up) &&
           a.camera.vertical_fov_degrees == b.camera.vertical_fov_degrees && a.display.exposure == b.display.exposure &&
           a.display.tone_map == b.display.tone_map && a.display.gamma == b.display.gamma && a.width == b.width &&
           a.height == b.height;
}

void FinalGatherView::update(const std::shared_ptr<const rad::Snapshot>& snapshot,
                             const std::shared_ptr<const rad::Mesh>& mesh, const rad::Camera& camera,
                             const DisplaySettings& display) {
    wanted_.snapshot = snapshot && mesh && snapshot->radiosity.size() == mesh->size() ? snapshot : nullptr;
    wanted_.mesh = wanted_.snapshot ? mesh : nullptr;
    wanted_.camera = camera;
    wanted_.display = display;
    const int w = std::max(16, std::min(view_w_, kMaxWidth));
    wanted_.width = w;
    wanted_.height = std::max(12, int(double(w) * view_h_ / std::max(view_w_, 1)));
    // The newest finished level to the texture.
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (finished_request_ >= 0 && (finished_request_ != shown_request_ || finished_level_ != shown_level_)) {
            texture_.upload(finished_);
            shown_request_ = finished_request_;
            shown_level_ = finished_level_;
        }
    }
    if (!wanted_.snapshot || (request_ > 0 && same(wanted_, running_))) return;
    // While the wish keeps changing (a running solve, an orbit) at most two renders a second.
    if (request_ > 0 && Clock::now() - started_ < std::chrono::milliseconds(500)) return;
    stop();
    start();
}

void FinalGatherView::start() {
    running_ = wanted_;
    const long id = ++request_;
    started_ = Clock::now();
    error_.clear();
    progress_ = 0;
    worker_ = std::thread([this, r = running_, id] {
#ifdef __linux__
        setpriority(PRIO_PROCESS, id_t(syscall(SYS_gettid)), 10);  // the window first
#endif
        try {
            const rad::DisplayChoice choice = rad::chooseDisplay(r.display.display_kernel, "final gather view");
            std::unique_ptr<rad::Display> display = choice.create();
            rad::RunContext context;  // seed 1: the same picture for the same solution
            display->prepare(*r.mesh, r.snapshot->radiosity, context);
            rad::lessons::SceneRenderer renderer(*r.mesh);
            for (int level = 0; level < kLevels && !stop_; ++level) {
                const int f = 1 << (kLevels - 1 - level);  // 8, 4, 2, 1
                rad::lessons::RenderSettings settings;
                settings.width = std::max(2, r.width / f);
                settings.height = std::max(2, r.height / f);
                settings.rays_per_axis = 1;
                settings.camera = r.camera;
                const double total = double(settings.width) * settings.height;
                std::atomic<long> done{0};
                progress_ = 0;
                const rad::fig::Image image = renderer.render(settings, [&](long element, const rad::Vec3& point,
                                                                       std::uint64_t key) {
                    if (stop_) throw Stopped();
                    if ((++done & 255) == 0) progress_ = double(done.load()) / total;
                    // B(x) = E(x) + rho(x) (direct + gathered), then as the scene view maps B.
                    const auto c = toneMapped(display->radiosityAt(element, point, key), r.display);
                    return rad::Rgb(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
                });
                Image rgba = Image::fromRgb(image.width, image.height, image.rgb);
                std::lock_guard<std::mutex> lock(mutex_);
                finished_ = std::move(rgba);
                finished_level_ = level;
                finished_request_ = id;
            }
        } catch (const Stopped&) {
        } catch (const std::exception& e) {
            std::lock_guard<std::mutex> lock(mutex_);
            error_ = e.what();
        }
    });
}

void FinalGatherView::draw(ImVec2 size) {
    const float line = ImGui::GetTextLineHeightWithSpacing();
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_.empty()) ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "%s", error_.c_str());
    }
    if (!wanted_.snapshot) {
        ImGui::TextDisabled("nothing solved yet: the final gather needs a solution");
    } else if (complete()) {
        ImGui::Text("final gather of iteration %ld, %dx%d, 1 ray per pixel", running_.snapshot->iteration,
                    texture_.width(), texture_.height());
    } else {
        const int rendering = shown_request_ == request_ ? shown_level_ + 2 : 1;  // 1-based
        ImGui::Text("final gather: rendering level %d of %d (1/%d size), %.0f%%", rendering, kLevels,
                    1 << (kLevels - rendering), 100.0 * progress_.load());
    }
    const ImVec2 avail(size.x, std::max(16.0f, size.y - line));
    view_w_ = int(avail.x);
    view_h_ = int(avail.y);
    if (!ready()) {
        rect_ = {0, 0, 0, 0};
        return;
    }
    // The picture at the slot's aspect, scaled up to fill it.
    const float scale = std::min(avail.x / float(texture_.width()), avail.y / float(texture_.height()));
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(texture_.id())),
                 ImVec2(texture_.width() * scale, texture_.height() * scale));
    const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    rect_ = {lo.x, lo.y, hi.x, hi.y};
}

}  // namespace sandbox
