#include "cli/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <thread>

namespace rad::cli {

namespace {
CancelToken& token() {
    static CancelToken interrupted;
    return interrupted;
}
}  // namespace

const CancelToken& interruptToken() { return token(); }

void watchForInterrupts() {
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    CancelToken interrupted = token();  // shares the flag
    std::thread([signals, interrupted]() mutable {
        for (int count = 0;; ++count) {
            int received = 0;
            if (sigwait(&signals, &received) != 0) continue;
            if (count > 0) _exit(kInterruptedExitStatus);  // the second one: no clean-up, now
            interrupted.cancel();
        }
    }).detach();
}

}  // namespace rad::cli
