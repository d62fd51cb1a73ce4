// The Lessons menu's catalogue, the narration panel and the lesson's measurement (lesson_panel.h).
#include "lesson_panel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/errors.h"

namespace fs = std::filesystem;
namespace lessons = rad::lessons;

namespace sandbox {

namespace {

ImFont* g_text_font = nullptr;   // narration
ImFont* g_title_font = nullptr;  // the lesson's title

const char* say(lessons::Language language, const char* en, const char* cs) {
    return language == lessons::Language::cs ? cs : en;
}

// Dark text on a light page: readable on a projector.
const ImVec4 kPage(0.97f, 0.96f, 0.92f, 1.0f), kInk(0.08f, 0.08f, 0.10f, 1.0f), kMuted(0.35f, 0.35f, 0.38f, 1.0f);
const ImVec4 kHeld(0.05f, 0.50f, 0.12f, 1.0f), kNotHeld(0.75f, 0.10f, 0.08f, 1.0f), kHighlight(0.95f, 0.60f, 0.0f, 1.0f);

}  // namespace

void LessonPanel::loadFonts() {
    ImGuiIO& io = ImGui::GetIO();
    io.Fonts->AddFontDefault();  // the first font stays the default of every other window
    // Basic Latin and Latin-1, Latin Extended-A (č, ř, ě, š, ž, ů, ...), Greek (rho), punctuation, arrows, math.
    static const ImWchar ranges[] = {0x0020, 0x017F, 0x0370, 0x03FF, 0x2000, 0x206F, 0x2190, 0x21FF, 0x2200, 0x22FF, 0};
    const char* regular = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
    const char* bold = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";
    std::error_code error;
    if (fs::exists(regular, error)) g_text_font = io.Fonts->AddFontFromFileTTF(regular, 21.0f, nullptr, ranges);
    if (fs::exists(bold, error)) g_title_font = io.Fonts->AddFontFromFileTTF(bold, 25.0f, nullptr, ranges);
    if (!g_title_font) g_title_font = g_text_font;
}

ImFont* LessonPanel::textFont() { return g_text_font; }

LessonPanel::LessonPanel() = default;

LessonPanel::~LessonPanel() { cancelAndJoin(); }

void LessonPanel::join() {
    if (worker_.joinable()) worker_.join();
}

void LessonPanel::cancel() {
    if (busy_) cancel_.cancel();
}

void LessonPanel::cancelAndJoin() {
    cancel();
    join();
}

const std::vector<LessonEntry>& LessonPanel::catalogue() {
    if (catalogue_read_) return catalogue_;
    catalogue_read_ = true;
    for (const fs::path& folder : lessons::listLessons(fs::path(RAD_SOURCE_DIR) / "lessons")) {
        LessonEntry entry;
        entry.folder = folder;
        try {
            const lessons::Lesson lesson = lessons::loadLesson(folder);
            entry.number = lesson.number;
            entry.title = lesson.title;
        } catch (const rad::UserError& e) {
            entry.error = e.what();
            entry.title = {folder.filename().string(), folder.filename().string()};
        }
        catalogue_.push_back(std::move(entry));
    }
    return catalogue_;
}

bool LessonPanel::open(const fs::path& path) {
    auto lesson = std::make_unique<lessons::Lesson>(lessons::loadLesson(path));  // a bad file keeps the open one
    cancelAndJoin();
    runner_.reset();
    lesson_ = std::move(lesson);
    runner_ = makeRunner();
    spent_ = false;
    shown_ = 0;
    std::lock_guard<std::mutex> lock(mutex_);
    published_ = Published{};
    return true;
}

std::unique_ptr<lessons::LessonRunner> LessonPanel::makeRunner() {
    lessons::RunnerOptions options;
    options.language = language_;
    options.log = [this](const std::string& line) {
        std::lock_guard<std::mutex> lock(mutex_);
        published_.activity = line;
        published_.fraction = 0;
    };
    options.progress = [this](const std::string& stage, double fraction) {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto cut = published_.activity.find(": ");
        published_.activity = published_.activity.substr(0, cut) + ": " + stage;
        published_.fraction = fraction;
    };
    options.warn = [](const std::string&) {};
    cancel_ = rad::CancelToken{};
    options.cancel = cancel_;
    return std::make_unique<lessons::LessonRunner>(*lesson_, options);
}

bool LessonPanel::close() {
    cancelAndJoin();
    runner_.reset();
    lesson_.reset();
    return true;
}

void LessonPanel::show(std::size_t step) {
    if (lesson_ && !lesson_->steps.empty()) shown_ = std::min(step, lesson_->steps.size() - 1);
}

LessonPipeline LessonPanel::pipelineAt(std::size_t step) const {
    LessonPipeline out;
    if (!lesson_) return out;
    for (std::size_t k = 0; k <= step && k < lesson_->steps.size(); ++k) {
        const lessons::Step& s = lesson_->steps[k];
        auto sub = [&](const std::string& text) {
            return s.series.empty() ? text : lessons::substitute(text, s.series.front());
        };
        const lessons::PipelineChange& c = s.pipeline;
        if (c.scene) {
            const fs::path written = sub(*c.scene);
            out.scene = (written.is_absolute() ? written : lesson_->folder / written).lexically_normal().string();
        }
        if (c.mesher) out.mesher = sub(*c.mesher);
        if (c.form_factors) out.form_factors = sub(*c.form_factors);
        if (c.solver) out.solver = sub(*c.solver);
    }
    return out;
}

bool LessonPanel::measureUpTo(std::size_t step) {
    if (!lesson_ || lesson_->steps.empty() || busy_) return false;
    join();
    if (spent_) {
        runner_ = makeRunner();
        spent_ = false;
    }
    const std::size_t last = std::min(step, lesson_->steps.size() - 1);
    if (runner_->next() > last) return true;  // measured already
    busy_ = true;
    worker_ = std::thread([this, last] {
        try {
            while (runner_->next() <= last) {
                runner_->runStep();
                std::lock_guard<std::mutex> lock(mutex_);
                published_.values = runner_->outcome().values;
                published_.measured = runner_->next();
            }
            if (runner_->next() == lesson_->steps.size()) {
                const bool held = runner_->checkClaim();
                std::lock_guard<std::mutex> lock(mutex_);
                published_.claim_checked = true;
                published_.held = held;
                published_.explanation = runner_->outcome().explanation;
            }
        } catch (const rad::Cancelled&) {
            // Stopped (cancel()): this runner is spent; the next measureUpTo() makes a fresh one.
            spent_ = true;
            std::lock_guard<std::mutex> lock(mutex_);
            published_ = Published{};
            published_.error = say(language_, "Stopped. \"Run this step\" measures again from the first step.",
                                   "Zastaveno. \"Spustit tento krok\" měří znovu od prvního kroku.");
        } catch (const std::exception& e) {
            std::lock_guard<std::mutex> lock(mutex_);
            published_.error = e.what();
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            published_.activity.clear();
        }
        busy_ = false;
    });
    return true;
}

LessonPanel::Published LessonPanel::published() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return published_;
}

std::string LessonPanel::valueText(const lessons::Value& value) {
    auto number = [](double x) {
        char text[32];
        std::snprintf(text, sizeof text, "%.4g", x);
        return std::string(text);
    };
    if (!value.series) return value.numbers.empty() ? std::string("-") : number(value.numbers.front());
    std::string out = "[";
    for (std::size_t i = 0; i < value.numbers.size(); ++i) out += (i ? ", " : "") + number(value.numbers[i]);
    return out + "]";
}

LessonPanel::Request LessonPanel::draw(ImVec2 pos, ImVec2 size, bool highlight_numbers) {
    Request request = Request::None;
    if (!lesson_ || lesson_->steps.empty()) return request;
    const lessons::Language lang = language_;
    const lessons::Step& step = lesson_->steps[shown_];
    const Published state = published();
    ImGui::SetNextWindowPos(pos);
    ImGui::SetNextWindowSize(size);
    ImGui::PushStyleColor(ImGuiCol_WindowBg, kPage);
    ImGui::PushStyleColor(ImGuiCol_Text, kInk);
    ImGui::PushStyleColor(ImGuiCol_TitleBg, ImVec4(0.20f, 0.30f, 0.45f, 1));
    ImGui::PushStyleColor(ImGuiCol_TitleBgActive, ImVec4(0.20f, 0.30f, 0.45f, 1));
    ImGui::PushStyleColor(ImGuiCol_Separator, ImVec4(0.6f, 0.6f, 0.6f, 1));
    ImGui::PushStyleColor(ImGuiCol_FrameBg, ImVec4(0.85f, 0.84f, 0.80f, 1));
    ImGui::PushStyleColor(ImGuiCol_PlotHistogram, ImVec4(0.25f, 0.45f, 0.75f, 1));
    char counter[64];
    std::snprintf(counter, sizeof counter, say(lang, ": step %zu of %zu", ": krok %zu z %zu"), shown_ + 1,
                  lesson_->steps.size());
    const std::string window_title = std::string(say(lang, "Lesson ", "Lekce ")) + lesson_->slug + counter + "###lesson";
    ImGui::Begin(window_title.c_str(), nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoBringToFrontOnFocus);
    const ImVec2 wp = ImGui::GetWindowPos(), ws = ImGui::GetWindowSize();
    rect_ = {wp.x, wp.y, wp.x + ws.x, wp.y + ws.y};
    if (g_title_font) ImGui::PushFont(g_title_font);
    ImGui::PushTextWrapPos(0);
    ImGui::TextUnformatted(lesson_->title.in(lang).c_str());
    ImGui::PopTextWrapPos();
    if (g_title_font) ImGui::PopFont();
    if (g_text_font) ImGui::PushFont(g_text_font);

    // Navigation.
    ImGui::BeginDisabled(shown_ == 0);
    if (ImGui::Button(say(lang, "< Back", "< Zpět"))) request = Request::Back;
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(shown_ + 1 >= lesson_->steps.size());
    if (ImGui::Button(say(lang, "Next >", "Další >"))) request = Request::Next;
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(busy_);
    if (ImGui::Button(say(lang, "Run this step", "Spustit tento krok"))) request = Request::RunStep;
    ImGui::EndDisabled();
    if (busy_) {
        ImGui::SameLine();
        if (ImGui::Button(say(lang, "Stop", "Zastavit"))) cancel();
        const std::string overlay = state.activity.empty() ? say(lang, "measuring...", "měří se...") : state.activity;
        ImGui::ProgressBar(state.fraction > 0 ? float(state.fraction) : float(std::fmod(0.5 * ImGui::GetTime(), 1.0)), ImVec2(-1, 0),
                           overlay.c_str());
    }
    ImGui::Separator();

    // The narration of the shown step (the introduction above the first one) and, below it, the
    // numbers: each scrolls on its own, so that the numbers stay in sight beside a long text.
    drawn_narration_ = step.narration.in(lang);
    const std::string intro = shown_ == 0 ? lesson_->narration.in(lang) : std::string();
    const ImGuiStyle& style = ImGui::GetStyle();
    const float wrap = ImGui::GetContentRegionAvail().x - style.ScrollbarSize;
    float text_h = ImGui::CalcTextSize(drawn_narration_.c_str(), nullptr, false, wrap).y + 2 * style.ItemSpacing.y;
    if (!intro.empty()) text_h += ImGui::CalcTextSize(intro.c_str(), nullptr, false, wrap).y + 2 * style.ItemSpacing.y;
    ImGui::BeginChild("narration", ImVec2(0, std::floor(std::min(text_h, ImGui::GetContentRegionAvail().y * 0.6f))), false);
    ImGui::PushTextWrapPos(0);
    if (!intro.empty()) {
        ImGui::TextColored(kMuted, "%s", intro.c_str());
        ImGui::Spacing();
    }
    drawn_step_ = shown_;
    ImGui::TextUnformatted(drawn_narration_.c_str());
    ImGui::PopTextWrapPos();
    ImGui::EndChild();
    ImGui::Separator();

    // The numbers measured so far, in the lesson's order.
    ImGui::BeginChild("numbers", ImVec2(0, 0), false);
    if (state.claim_checked) {
        ImGui::PushTextWrapPos(0);
        ImGui::TextColored(kMuted, "%s", say(lang, "Claim", "Tvrzení"));
        ImGui::TextUnformatted(lesson_->claim.text.in(lang).c_str());
        ImGui::TextColored(state.held ? kHeld : kNotHeld, "%s",
                           state.held ? say(lang, "held", "platí") : say(lang, "NOT held", "NEPLATÍ"));
        ImGui::SameLine();
        ImGui::TextColored(kMuted, "%s", state.explanation.c_str());
        ImGui::PopTextWrapPos();
        ImGui::Separator();
    }
    ImGui::TextColored(kMuted, "%s", say(lang, "Measured", "Změřeno"));
    std::size_t count = 0;
    for (std::size_t k = 0; k < lesson_->steps.size(); ++k) {
        for (const auto* list : {&lesson_->steps[k].measure, &lesson_->steps[k].derive})
            for (const lessons::Measure& m : *list) {
                const auto it = state.values.find(m.name);
                if (it == state.values.end()) continue;
                ++count;
                ImGui::PushTextWrapPos(0);
                ImGui::Text("%s = %s", m.name.c_str(), valueText(it->second).c_str());
                if (!m.text.empty()) {
                    ImGui::SameLine();
                    ImGui::TextColored(kMuted, "(%s)", m.text.in(lang).c_str());
                }
                ImGui::PopTextWrapPos();
            }
    }
    if (count == 0)
        ImGui::TextColored(kMuted, "%s",
                           say(lang, "nothing yet: \"Run this step\" measures it", "zatím nic: \"Spustit tento krok\" ho změří"));
    if (!state.error.empty()) {
        ImGui::PushTextWrapPos(0);
        ImGui::TextColored(kNotHeld, "%s", state.error.c_str());
        ImGui::PopTextWrapPos();
    }
    if (highlight_numbers) {
        // The step points at its chart: in the sandbox, these numbers.
        const ImVec2 cp = ImGui::GetWindowPos(), cs = ImGui::GetWindowSize();
        ImGui::GetWindowDrawList()->AddRect(ImVec2(cp.x + 1, cp.y + 1), ImVec2(cp.x + cs.x - 1, cp.y + cs.y - 1),
                                            ImGui::ColorConvertFloat4ToU32(kHighlight), 0, 0, 4.0f);
    }
    ImGui::EndChild();
    if (g_text_font) ImGui::PopFont();
    ImGui::End();
    ImGui::PopStyleColor(7);
    return request;
}

}  // namespace sandbox
