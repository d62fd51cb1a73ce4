// Ctrl-C (SIGINT) and SIGTERM for the `radiosity` command: the first one cancels the run through
// its cancel token (the stages check it between rows, steps and chunks), so the command stops
// within about a second, removes its partial output and exits 130; a second one exits at once.
#pragma once

#include "core/context.h"

namespace rad::cli {

// Blocks SIGINT and SIGTERM in this thread (call it first in main, before any thread starts, so
// that every thread inherits the mask) and starts a thread that waits for them.
void watchForInterrupts();
// The token the signals cancel: give it to every RunContext of the command.
const CancelToken& interruptToken();
constexpr int kInterruptedExitStatus = 130;  // 128 + SIGINT, as shells report it

}  // namespace rad::cli
