// The progress line of the `radiosity` command (solve, reference, study).
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "core/context.h"

namespace rad::cli {

// Progress: a line on stderr rewritten in place when stderr is a terminal; otherwise a line
// per 10% on stdout, with the rest of the run's log, so that stderr carries only warnings
// and errors (a failing run's stderr is its one-line error).
class ProgressLine {
public:
    explicit ProgressLine(bool quiet);
    void operator()(const std::string& stage, double fraction);
private:
    bool quiet_, tty_;
    std::mutex mutex_;
    std::string stage_, started_stage_;
    int percent_ = -1;
    std::chrono::steady_clock::time_point last_{}, started_{};
};

// The run context of a command: Ctrl-C cancels it (cli/interrupt.h), progress goes to
// `progress`, warnings to stderr (none when quiet).
RunContext commandContext(ProgressLine& progress, std::uint64_t seed, int threads, bool quiet);

}  // namespace rad::cli
