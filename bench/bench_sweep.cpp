// bench_sweep: how close a gathering sweep comes to the machine's memory bandwidth.
//
// A sweep of a gathering solver streams the dense F once (plus once more for the exact
// residual), so its speed limit is memory bandwidth. Baseline: a STREAM-like triad
// a = b + s c over arrays far larger than the caches, measured in the same run with the
// same thread count (1 for Gauss-Seidel, which is sequential; every core for Jacobi,
// whose rows are independent). Figure: bytes of F read per second / triad bytes per
// second. Target >= 0.6.
//
//   bench_sweep [--elements N] [--sweeps K]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/aligned.h"
#include "core/stages.h"

using namespace rad;
using Clock = std::chrono::steady_clock;

namespace {

// Synthetic rows: the sweep's speed does not depend on the values, only on N.
class SyntheticRows final : public FormFactorKernel {
public:
    void computeRow(std::size_t i, std::span<double> row, const RunContext&) const override {
        const double value = 0.9 / double(row.size());
        for (std::size_t j = 0; j < row.size(); ++j) row[j] = j == i ? 0.0 : value;
    }
    bool accountsForOcclusion() const override { return true; }
};

Mesh syntheticMesh(std::size_t n) {
    Mesh mesh;
    mesh.surfaces.push_back({"s", Rgb(0.5), Rgb(1.0)});
    for (std::size_t i = 0; i < n; ++i) {
        Element e;
        e.area = 1.0;
        e.reflectance = Rgb(0.5, 0.4, 0.3);
        e.emission = i % 7 == 0 ? Rgb(1.0) : Rgb(0.0);
        mesh.elements.push_back(e);
    }
    return mesh;
}

double triadBytesPerSecond(int threads) {
    const std::size_t n = 16u << 20;  // 3 arrays x 128 MiB
    // Aligned like F and B (core/aligned.h), so the baseline is the machine's best triad.
    AlignedVector<double> a(n), b(n, 1.0), c(n, 2.0);
    tbb::task_arena arena(threads);
    double best = 0.0;
    for (int repeat = 0; repeat < 5; ++repeat) {
        const auto start = Clock::now();
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 16), [&](const auto& r) {
                for (std::size_t k = r.begin(); k != r.end(); ++k) a[k] = b[k] + 3.0 * c[k];  // a = b + s c
            });
        });
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        best = std::max(best, 3.0 * double(n) * sizeof(double) / seconds);
    }
    if (a[n / 2] != 7.0) std::printf("triad check failed\n");
    return best;
}

double sweepBytesPerSecond(const std::string& solver_spec, std::size_t n, int sweeps, int threads) {
    Mesh mesh = syntheticMesh(n);
    auto kernel = std::make_shared<SyntheticRows>();
    tbb::task_arena arena(threads);
    FormFactorMatrix matrix(kernel, mesh, RunContext{});
    arena.execute([&] { matrix.computeAll(); });
    RadiositySystem system{mesh, &matrix};
    const auto choice = registry<Solver>().get(solver_spec, "bench");
    auto solver = choice.create(resolveParams(choice.params, {solver_spec, {}}, "bench"));
    SolverState state;
    arena.execute([&] { solver->init(system, state); });
    double best = 0.0;
    for (int k = 0; k < sweeps; ++k) {
        const auto start = Clock::now();
        arena.execute([&] { solver->step(system, state); });
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        // A sweep reads F twice: the gathering pass and the exact residual.
        best = std::max(best, 2.0 * FormFactorMatrix::denseBytes(n) / seconds);
    }
    return best;
}

}  // namespace

int main(int argc, char** argv) {
    std::size_t n = 4096;
    int sweeps = 5;
    for (int a = 1; a + 1 < argc; a += 2) {
        if (!std::strcmp(argv[a], "--elements")) n = std::stoul(argv[a + 1]);
        if (!std::strcmp(argv[a], "--sweeps")) sweeps = std::stoi(argv[a + 1]);
    }
    const int cores = int(std::thread::hardware_concurrency());
    std::printf("gathering sweep vs memory triad, N = %zu (F = %.0f MB)\n", n, FormFactorMatrix::denseBytes(n) / 1e6);
    std::printf("%-14s %7s %14s %14s %7s %7s\n", "solver", "threads", "sweep GB/s", "triad GB/s", "ratio", "target");
    struct Case { const char* solver; int threads; };
    bool all = true;
    for (const Case& c : {Case{"gauss_seidel", 1}, Case{"jacobi", cores}}) {
        const double triad = triadBytesPerSecond(c.threads);
        const double sweep = sweepBytesPerSecond(c.solver, n, sweeps, c.threads);
        const double ratio = sweep / triad;
        all &= ratio >= 0.6;
        std::printf("%-14s %7d %14.2f %14.2f %7.2f %7s %s\n", c.solver, c.threads, sweep / 1e9, triad / 1e9, ratio,
                    ">=0.6", ratio >= 0.6 ? "PASS" : "FAIL");
    }
    return all ? 0 : 1;
}
