// The sandbox's lessons (lessons/NN_slug/lesson.json, read by rad_lessons): the catalogue
// for the Lessons menu, the narration panel, and the lesson's measurement.
//
// The narration panel shows the lesson's title, the shown step's narration in the chosen
// language (English / Czech), Back / Next / "Run this step", the numbers measured so far
// (name = value, filling in step by step) and, once the last step was measured, the claim
// with held / not held. The measurement is the headless runner's (rad::lessons::LessonRunner,
// the same numbers as `radiosity lesson`), run on a worker thread of this panel: the UI thread
// only copies what the worker published. What the step does to the sandbox's own pipeline A
// (scene, kernels, actions, views) is the App's (app.cpp: applyLessonStep), from
// pipelineAt(): the step's pipeline after every step before it.
#pragma once

#include <array>
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <imgui.h>

#include "lessons/lesson.h"
#include "lessons/runner.h"

namespace sandbox {

struct LessonEntry {
    std::filesystem::path folder;
    int number = 0;
    rad::lessons::Text title;
    std::string error;  // the lesson file's error (the entry is shown disabled)
};

// The pipeline of a step: what every step up to it set. A series step (one run per value) is
// measured over all its values; pipeline A shows its first value (the cheapest, in every lesson
// so far the coarsest mesh or the fewest samples). The scene is a full path; unset kernels are
// the scene's.
struct LessonPipeline {
    std::string scene;
    std::optional<std::string> mesher, form_factors, solver;
};

class LessonPanel {
public:
    LessonPanel();
    ~LessonPanel();  // cancels the measurement of the step it is in (about a second)
    LessonPanel(const LessonPanel&) = delete;
    LessonPanel& operator=(const LessonPanel&) = delete;

    // The fonts of the panel (DejaVu Sans with the Czech letters; the sandbox's other windows
    // keep ImGui's default font). Call once after ImGui::CreateContext().
    static void loadFonts();
    static ImFont* textFont();  // null when DejaVu Sans is missing

    void setLanguage(rad::lessons::Language language) { language_ = language; }
    rad::lessons::Language language() const { return language_; }
    // The lessons under <source>/lessons (read once).
    const std::vector<LessonEntry>& catalogue();

    // Opens a lesson (its folder or lesson.json): throws rad::UserError "FILE:LINE: what".
    // A measurement that runs is cancelled first (open and close return within about a second).
    bool open(const std::filesystem::path& path);
    bool close();
    bool isOpen() const { return lesson_ != nullptr; }
    const rad::lessons::Lesson& lesson() const { return *lesson_; }
    std::size_t shown() const { return shown_; }  // the step shown, 0-based
    void show(std::size_t step);
    LessonPipeline pipelineAt(std::size_t step) const;

    // Measures every step up to `step` not measured yet, in order, on the worker; after the last
    // step, the claim. False while a measurement runs.
    bool measureUpTo(std::size_t step);
    bool busy() const { return busy_.load(); }
    // Stops the measurement without waiting: the runner's cancel token (RunnerOptions::cancel)
    // makes it throw within about a second; the steps measured so far are forgotten (a cancelled
    // runner is spent) and "Run this step" measures again from the first step.
    void cancel();

    struct Published {
        std::map<std::string, rad::lessons::Value> values;
        std::size_t measured = 0;  // steps measured
        bool claim_checked = false, held = false;
        std::string explanation, error, activity;
        double fraction = 0;  // of the runner's current stage
    };
    Published published() const;  // a copy

    enum class Request { None, Back, Next, RunStep, Close };
    // The panel in a fixed window; `highlight_numbers`: the step points at its measured numbers.
    Request draw(ImVec2 pos, ImVec2 size, bool highlight_numbers);
    // What the last draw() showed (the state JSON of scripted mode).
    const std::string& drawnNarration() const { return drawn_narration_; }
    std::size_t drawnStep() const { return drawn_step_; }
    const std::array<float, 4>& rect() const { return rect_; }

    static std::string valueText(const rad::lessons::Value& value);

private:
    void join();
    void cancelAndJoin();
    std::unique_ptr<rad::lessons::LessonRunner> makeRunner();  // over lesson_, with a fresh cancel token
    rad::CancelToken cancel_;  // the current runner's (read and replaced on the UI thread only)
    bool spent_ = false;       // the runner was cancelled (set by the worker, read after join())
    rad::lessons::Language language_ = rad::lessons::Language::en;
    bool catalogue_read_ = false;
    std::vector<LessonEntry> catalogue_;
    std::unique_ptr<rad::lessons::Lesson> lesson_;
    std::unique_ptr<rad::lessons::LessonRunner> runner_;
    std::size_t shown_ = 0;
    std::thread worker_;
    std::atomic<bool> busy_{false};
    mutable std::mutex mutex_;  // guards published_
    Published published_;
    std::string drawn_narration_;
    std::size_t drawn_step_ = 0;
    std::array<float, 4> rect_{0, 0, 0, 0};
};

}  // namespace sandbox
