// ThreadSanitizer check of the driver's snapshot sharing (built and run by run_tsan.sh).
// A rad::Driver solves a closed box room (tests/scene_builders.h) on the main thread with
// a shooting solver (southwell) and a one-row gathering step (gauss_seidel:step=row),
// for thousands of iterations with a snapshot at each, while a reader thread
//   * hammers latest() and history() and reads every value of what it gets, and
//   * takes one snapshot and holds it while it sleeps far longer than the solve takes.
// Checks: TSan reports no race (run_tsan.sh fails on any report); a held snapshot never
// changes; iterations seen by the reader never go back; and the solver is never blocked
// by the reader: the solve with a reader asleep on a snapshot takes about as long as
// the solve alone, far less than the reader's sleep.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "../scene_builders.h"
#include "core/driver.h"

namespace {

using Clock = std::chrono::steady_clock;

int failures = 0;
#define CHECK(condition, ...)                                          \
    do {                                                               \
        if (!(condition)) {                                            \
            std::printf("FAILED %s:%d: %s: ", __FILE__, __LINE__, #condition); \
            std::printf(__VA_ARGS__);                                  \
            std::printf("\n");                                         \
            ++failures;                                                \
        }                                                              \
    } while (0)

double seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// Every value of a snapshot, summed: the reader touches all the memory the solver wrote.
double checksum(const rad::Snapshot& s) {
    double sum = double(s.iteration) + s.residual + double(s.last_element);
    for (const rad::Rgb& b : s.radiosity) sum += b.r + 2 * b.g + 3 * b.b;
    for (const rad::Rgb& u : s.unshot) sum += u.r + u.g + u.b;
    for (const rad::Rgb& r : s.residual_per_element) sum += r.r + r.g + r.b;
    return sum;
}

struct ReaderStats {
    long reads = 0, histories = 0, max_iteration = -1;
    double held_for_s = 0;
};

// Reads until `done`; if `hold_s` > 0, holds the first snapshot of an iteration > 0 for
// that long (asleep) before going on.
// `previous_last` is the last iteration of the solve before (latest() shows it until the
// new solve publishes its iteration 0): iterations may go back once, from there.
void reader(const rad::Driver& driver, const std::atomic<bool>& done, double hold_s, long previous_last,
            ReaderStats& stats) {
    long last_iteration = -1;
    bool restarted = false, held = hold_s <= 0;
    while (!done.load()) {
        const auto snapshot = driver.latest();
        if (!snapshot) continue;
        if (last_iteration < 0 && snapshot->iteration != previous_last) restarted = true;  // new solve already
        if (snapshot->iteration < last_iteration) {
            CHECK(!restarted && last_iteration == previous_last, "iteration went back from %ld to %ld",
                  last_iteration, snapshot->iteration);
            restarted = true;
        }
        last_iteration = snapshot->iteration;
        stats.max_iteration = std::max(stats.max_iteration, snapshot->iteration);
        const double sum = checksum(*snapshot);
        CHECK(std::isfinite(sum), "non-finite snapshot at iteration %ld", snapshot->iteration);
        ++stats.reads;
        if (stats.reads % 16 == 0) {
            const auto history = driver.history();
            long previous = -1;
            for (const auto& h : history) {
                CHECK(h->iteration > previous, "history out of order: %ld after %ld", h->iteration, previous);
                previous = h->iteration;
                (void)checksum(*h);
            }
            ++stats.histories;
        }
        if (!held && snapshot->iteration > 0 && (restarted || previous_last < 0)) {
            held = true;
            const auto start = Clock::now();
            std::this_thread::sleep_for(std::chrono::duration<double>(hold_s));
            stats.held_for_s = seconds(start);
            CHECK(checksum(*snapshot) == sum, "a held snapshot changed (iteration %ld)", snapshot->iteration);
        }
    }
}

void run(const std::string& solver, double mesh_edge) {
    std::printf("== %s, uniform:max_edge=%g\n", solver.c_str(), mesh_edge);
    rad::DriverOptions options;
    options.threads = 1;         // one worker: no cross-thread TBB tasks (TBB is not instrumented)
    options.snapshot_every = 1;  // a snapshot at every iteration
    const rad::Scene room = rad::test::boxRoom(0.5, 1.0, 0.0);
    auto driver = rad::test::makeDriver(room, "uniform:max_edge=" + rad::test::num(mesh_edge), "exact", solver, options);
    std::printf("   %zu elements\n", driver->mesh().size());

    // Warm-up: the form-factor rows the solver needs are computed and cached.
    auto start = Clock::now();
    rad::SolveSummary summary = driver->solve();
    std::printf("   warm-up solve: %ld iterations, residual %.3g, %.2f s\n", summary.iterations, summary.residual,
                seconds(start));
    CHECK(summary.iterations >= 2000, "only %ld iterations: mesh finer", summary.iterations);

    // The solve alone.
    start = Clock::now();
    summary = driver->solve();
    const double alone_s = seconds(start);
    std::printf("   solve alone: %.3f s\n", alone_s);

    // With a reader that hammers latest()/history().
    {
        std::atomic<bool> done{false};
        ReaderStats stats;
        std::thread thread(reader, std::cref(*driver), std::cref(done), 0.0, summary.iterations, std::ref(stats));
        start = Clock::now();
        const rad::SolveSummary again = driver->solve();
        const double busy_s = seconds(start);
        done = true;
        thread.join();
        std::printf("   solve with a busy reader: %.3f s (%ld snapshots read, %ld histories, up to iteration %ld)\n",
                    busy_s, stats.reads, stats.histories, stats.max_iteration);
        CHECK(again.iterations == summary.iterations, "%ld iterations, %ld alone", again.iterations, summary.iterations);
        CHECK(stats.reads > 0, "the reader read nothing");
        CHECK(driver->latest()->iteration == summary.iterations, "last snapshot is not the last iteration");
    }

    // With a reader asleep on a snapshot for much longer than the solve takes.
    {
        const double hold_s = std::max(2.0, 5.0 * alone_s);
        std::atomic<bool> done{false};
        ReaderStats stats;
        std::thread thread(reader, std::cref(*driver), std::cref(done), hold_s, summary.iterations, std::ref(stats));
        start = Clock::now();
        const rad::SolveSummary again = driver->solve();
        const double held_s = seconds(start);
        done = true;
        thread.join();
        std::printf("   solve while the reader sleeps %.2f s on a snapshot: %.3f s (alone %.3f s)\n", hold_s, held_s,
                    alone_s);
        CHECK(again.iterations == summary.iterations, "%ld iterations, %ld alone", again.iterations, summary.iterations);
        CHECK(stats.held_for_s >= hold_s * 0.99, "the reader did not hold a snapshot (%.2f s)", stats.held_for_s);
        // Not blocked: about the solve's own time (slack for a loaded machine), and far
        // below the time the reader held its snapshot.
        CHECK(held_s < 2.0 * alone_s + 0.5, "the solve took %.3f s with a sleeping reader, %.3f s alone", held_s,
              alone_s);
        CHECK(held_s < 0.5 * hold_s, "the solve (%.3f s) waited for the reader's sleep (%.2f s)", held_s, hold_s);
    }
}

}  // namespace

int main(int argc, char** argv) {
    const double edge = argc > 1 ? std::atof(argv[1]) : 0.125;
    const auto start = Clock::now();
    run("southwell:tolerance=1e-300,max_iterations=6000", edge);
    run("gauss_seidel:step=row,tolerance=1e-300,max_iterations=6000", edge);
    std::printf("driver_tsan: %s in %.1f s\n", failures == 0 ? "passed" : "FAILED", seconds(start));
    return failures == 0 ? 0 : 1;
}
