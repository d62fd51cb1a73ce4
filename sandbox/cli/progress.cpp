#include "cli/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "cli/interrupt.h"

namespace rad::cli {

ProgressLine::ProgressLine(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}

void ProgressLine::operator()(const std::string& stage, double fraction) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    const int percent = int(fraction * 100.0);
    if (tty_) {
        if (stage == stage_ && percent == percent_ && fraction < 1.0) return;
        if (now - last_ < std::chrono::milliseconds(100) && fraction < 1.0 && stage == stage_) return;
        char bar[31];
        const int filled = std::min(30, std::max(0, int(fraction * 30.0)));
        for (int k = 0; k < 30; ++k) bar[k] = k < filled ? '#' : '.';
        bar[30] = '\0';
        std::fprintf(stderr, "\r%-14s [%s] %3d%% ", stage.c_str(), bar, percent);
        if (fraction >= 1.0) std::fprintf(stderr, "\n");
    } else {
        // Not a terminal: a line per 10%, and only for a stage that has run for a second
        // (so that a fast run, or an error right after meshing, prints nothing else).
        if (stage != started_stage_) {
            started_stage_ = stage;
            started_ = now;
        }
        if (now - started_ < std::chrono::seconds(1)) return;
        if (stage == stage_ && percent / 10 == percent_ / 10 && fraction < 1.0) return;
        if (stage == stage_ && percent == percent_) return;
        std::fprintf(stdout, "%s %d%%\n", stage.c_str(), percent);
        std::fflush(stdout);
    }
    std::fflush(stderr);
    stage_ = stage;
    percent_ = percent;
    last_ = now;
}

RunContext commandContext(ProgressLine& progress, std::uint64_t seed, int threads, bool quiet) {
    RunContext context;
    context.cancel = interruptToken();
    context.seed = seed;
    context.threads = threads;
    context.progress = [&progress](const std::string& stage, double fraction) { progress(stage, fraction); };
    context.warn = [quiet](const std::string& message) {
        if (!quiet) std::cerr << "warning: " << message << '\n';
    };
    return context;
}

}  // namespace rad::cli
