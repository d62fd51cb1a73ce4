// The form-factor conformance properties (conformance/form_factor_checks.h).
#include "conformance/form_factor_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <tuple>

#include "core/driver.h"

namespace rad::conformance {
namespace {

// Two directly opposed parallel rectangles a x b at distance c (Howell's catalogue, C-11).
double opposedRectangles(double a, double b, double c) {
    const double X = a / c, Y = b / c, x1 = 1.0 + X * X, y1 = 1.0 + Y * Y;
    return 2.0 / (std::numbers::pi * X * Y) *
           (std::log(std::sqrt(x1 * y1 / (x1 + Y * Y))) + X * std::sqrt(y1) * std::atan(X / std::sqrt(y1)) +
            Y * std::sqrt(x1) * std::atan(Y / std::sqrt(x1)) - X * std::atan(X) - Y * std::atan(Y));
}

// From a rectangle of width w to a perpendicular one of height h sharing an edge of length l
// (Howell's catalogue, C-14), W = w / l, H = h / l.
double perpendicularRectangles(double w, double h, double l) {
    const double W = w / l, H = h / l, W2 = W * W, H2 = H * H, S = W2 + H2;
    const double log_term = std::log((1.0 + W2) * (1.0 + H2) / (1.0 + S)) +
                            W2 * std::log(W2 * (1.0 + S) / ((1.0 + W2) * S)) +
                            H2 * std::log(H2 * (1.0 + S) / ((1.0 + H2) * S));
    return (W * std::atan(1.0 / W) + H * std::atan(1.0 / H) - std::sqrt(S) * std::atan(1.0 / std::sqrt(S)) +
            0.25 * log_term) / (std::numbers::pi * W);
}

InputPolygon quad(const Vec3& o, const Vec3& u, const Vec3& v, int surface) {
    InputPolygon p;
    p.vertices = {o, o + u, o + u + v, o + v};  // faces along u x v
    p.surface = surface;
    p.where = {"check", 0};
    return p;
}

Scene named(const char* name, std::vector<const char*> surfaces) {
    Scene scene;
    scene.name = name;
    scene.path = std::string(name) + " (built by the check)";
    for (const char* s : surfaces) scene.surfaces.push_back({s, Rgb(0.5), Rgb(0.0)});
    scene.surfaces[0].emitted_radiosity = Rgb(1.0);
    return scene;
}

Scene closedBox() {
    Scene scene = named("check_box", {"floor", "ceiling", "wall_x0", "wall_x1", "wall_z0", "wall_z1"});
    scene.polygons.push_back(quad({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, 0));
    scene.polygons.push_back(quad({0, 1, 0}, {1, 0, 0}, {0, 0, 1}, 1));
    scene.polygons.push_back(quad({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 2));
    scene.polygons.push_back(quad({1, 0, 0}, {0, 0, 1}, {0, 1, 0}, 3));
    scene.polygons.push_back(quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 4));
    scene.polygons.push_back(quad({0, 0, 1}, {0, 1, 0}, {1, 0, 0}, 5));
    return scene;
}

// Unit squares at z = 0 (facing +z) and z = 1 (facing -z); with a blocker, a 1.6 x 1.6 plate
// at z = 0.5 (both faces, so that it blocks from either side).
Scene parallelSquares(bool blocker) {
    Scene scene = blocker ? named("check_blocked_squares", {"bottom", "top", "blocker"})
                          : named("check_parallel_squares", {"bottom", "top"});
    scene.polygons.push_back(quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0));
    scene.polygons.push_back(quad({0, 0, 1}, {0, 1, 0}, {1, 0, 0}, 1));
    if (blocker) {
        scene.polygons.push_back(quad({-0.3, -0.3, 0.5}, {1.6, 0, 0}, {0, 1.6, 0}, 2));
        scene.polygons.push_back(quad({-0.3, -0.3, 0.5}, {0, 1.6, 0}, {1.6, 0, 0}, 2));
    }
    return scene;
}

// Unit squares sharing the edge x = y = 0: one in the plane y = 0 (facing +y), one in x = 0 (facing +x).
Scene perpendicularSquares() {
    Scene scene = named("check_perpendicular_squares", {"floor", "wall"});
    scene.polygons.push_back(quad({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, 0));
    scene.polygons.push_back(quad({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 1));
    return scene;
}

const char* kMeaning[] = {
    // valid rows
    "A form factor is a fraction of the power leaving element i, so it lies in [0, 1], and a planar element does not "
    "see itself; a cosine taken with the wrong sign, or a division by a zero distance, breaks it.",
    // row sums
    "Inside a closed box every ray leaving an element lands somewhere, so each row sums to 1; forgetting a 1/pi, an "
    "area A_j, or counting back faces breaks it.",
    // reciprocity
    "The power exchanged between two surfaces is symmetric, A_S F_ST = A_T F_TS; a kernel that uses the receiver's "
    "area where the sender's belongs, or a cosine of the wrong element, breaks it.",
    // parallel squares
    "Two unit squares one apart exchange F = 0.1998 (Howell's catalogue C-11); a missing cosine or a wrong distance "
    "power (1/r instead of 1/r^2) breaks it.",
    // perpendicular
    "Two unit squares meeting at a right angle exchange F = 0.2000 (Howell C-14); near the shared edge 1/r^2 is large, "
    "and a point-to-point kernel that is not integrated there over- or under-counts it.",
    // blocker
    "A plate between the two squares hides them from each other, so F = 0; a kernel that says it sees occluders but "
    "traces no shadow ray (or only from the centre of a plate it misses) breaks it.",
    // deterministic
    "The same seed must give the same form factors on any thread count; a random generator shared between the "
    "threads that compute rows breaks it.",
    // statistics
    "A Monte Carlo estimate must be unbiased with a spread that falls as 1/sqrt(N): over 8 seeds its mean lies within "
    "4 standard errors of the exact value, and 4x the samples halve its spread; a biased sampler (not cosine-weighted, "
    "points not uniform) breaks the first, an estimator of infinite variance (1/r^2 near a shared edge) the second.",
};
enum Property { kValid, kRowSums, kReciprocity, kParallel, kPerpendicular, kBlocker, kDeterministic, kStatistics, kCount };
const char* kNames[] = {"valid rows", "row sums", "reciprocity", "parallel squares",
                        "perpendicular", "blocker", "deterministic", "statistics"};

// A kernel's rows on a scene's mesh, and the surface totals A_S F_ST.
struct Matrix {
    std::string scene;
    std::vector<std::vector<double>> F;
    std::vector<double> area;                 // per element
    std::vector<int> surface;                 // per element
    std::vector<double> surface_area;         // per surface
    std::vector<std::vector<double>> total;   // A_S F_ST = sum_{i in S} A_i sum_{j in T} F_ij
    double surfaceFormFactor(int s, int t) const { return total[std::size_t(s)][std::size_t(t)] / surface_area[std::size_t(s)]; }
};

class FormFactorChecker {
public:
    explicit FormFactorChecker(const std::string& spec) : spec_(spec) {
        const StageChoice<FormFactorKernel> choice = chooseKernel<FormFactorKernel>(spec, "check");  // UserError
        choice_ = parseKernelChoice(spec);
        for (const ParamSpec& p : choice.entry->params) has_samples_ |= p.name == "samples";
        report_.stage = "form-factors";
        report_.spec = spec;
        for (int p = 0; p < kCount; ++p) report_.properties.push_back({kNames[p], Outcome::Pass, "", kMeaning[p]});
    }

    CheckReport run() {
        Matrix box, parallel, perpendicular, blocked;
        const bool ok = compute(closedBox(), 0.25, spec_, 1, 0, box) && compute(parallelSquares(false), 0.2, spec_, 1, 0, parallel) &&
                        compute(perpendicularSquares(), 0.2, spec_, 1, 0, perpendicular) &&
                        compute(parallelSquares(true), 0.2, spec_, 1, 0, blocked);
        if (!ok) return unjudged();
        for (const Matrix* m : {&box, &parallel, &perpendicular, &blocked}) validRows(*m);
        const double exact_parallel = opposedRectangles(1, 1, 1), exact_perpendicular = perpendicularRectangles(1, 1, 1);
        Matrix other_seed;
        randomised_ = compute(parallelSquares(false), 0.2, spec_, 2, 0, other_seed) && other_seed.F != parallel.F;
        if (!randomised_) {
            rowSums(box, "");
            reciprocity(box, "check_box");
            reciprocity(perpendicular, "perpendicular squares");
            analytic(kParallel, parallel.surfaceFormFactor(0, 1), exact_parallel, "F bottom -> top");
            analytic(kPerpendicular, perpendicular.surfaceFormFactor(0, 1), exact_perpendicular, "F floor -> wall");
        } else {
            // One seed's estimate is noisy: a randomised kernel is judged by the mean of 8 seeds.
            Seeds p, q, b;
            if (!seeds(parallelSquares(false), 0.2, spec_, p) || !seeds(perpendicularSquares(), 0.2, spec_, q) ||
                !seeds(closedBox(), 0.25, spec_, b))
                return unjudged();
            rowSums(meanRows(b), "each row's mean over 8 seeds, ");
            statisticalReciprocity(b, "check_box");
            statisticalReciprocity(q, "perpendicular squares");
            statisticalAnalytic(kParallel, p, exact_parallel, "F bottom -> top");
            statisticalAnalytic(kPerpendicular, q, exact_perpendicular, "F floor -> wall");
        }
        blocker(blocked);
        deterministic(parallel);
        statistics();
        return unjudged();
    }

private:
    // What a computation that threw (told under valid rows) left unjudged is NOT RUN, never PASS.
    CheckReport unjudged() {
        report_.notRunUnjudged("not judged: computing the rows it needs threw (see valid rows)");
        return report_;
    }
    void fail(Property p, const std::string& numbers) {
        PropertyResult& r = report_.properties[std::size_t(p)];
        if (r.outcome == Outcome::Fail) return;
        r.outcome = Outcome::Fail;
        r.numbers = numbers;
    }
    void note(Property p, const std::string& numbers) {
        PropertyResult& r = report_.properties[std::size_t(p)];
        if (r.outcome != Outcome::Pass) return;
        r.numbers += (r.numbers.empty() ? "" : "; ") + numbers;
    }
    void skip(Property p, const std::string& why) {
        report_.properties[std::size_t(p)].outcome = Outcome::Skip;
        report_.properties[std::size_t(p)].numbers = why;
    }

    bool compute(const Scene& scene, double max_edge, const std::string& spec, std::uint64_t seed, int threads, Matrix& out) {
        DriverOptions options;
        options.seed = seed;
        options.threads = threads;
        auto driver = std::make_unique<Driver>(std::make_shared<Scene>(scene), options, RunContext{});
        try {
            driver->setMesher(chooseKernel<Mesher>(format("uniform:max_edge=%.17g", max_edge), "check"));
            driver->setFormFactors(chooseKernel<FormFactorKernel>(spec, "check"));
            driver->setSolver(chooseKernel<Solver>("direct", "check"));
            const Mesh& mesh = driver->mesh();
            FormFactorMatrix& matrix = driver->formFactors();
            matrix.computeAll();
            const std::size_t n = mesh.size();
            out.scene = scene.name;
            out.F.assign(n, std::vector<double>(n));
            for (std::size_t i = 0; i < n; ++i)
                for (std::size_t j = 0; j < n; ++j) out.F[i][j] = matrix.at(i, j);
            out.area.clear();
            out.surface.clear();
            out.surface_area.assign(scene.surfaces.size(), 0.0);
            out.total.assign(scene.surfaces.size(), std::vector<double>(scene.surfaces.size(), 0.0));
            for (const Element& e : mesh.elements) {
                out.area.push_back(e.area);
                out.surface.push_back(e.surface);
                out.surface_area[std::size_t(e.surface)] += e.area;
            }
            for (std::size_t i = 0; i < n; ++i)
                for (std::size_t j = 0; j < n; ++j)
                    out.total[std::size_t(out.surface[i])][std::size_t(out.surface[j])] += out.area[i] * out.F[i][j];
            occlusion_ = driver->formFactorKernel().entry->create(driver->formFactorKernel().params)->accountsForOcclusion();
        } catch (const std::exception& e) {
            fail(kValid, scene.name + ": computing the rows threw: " + e.what());
            return false;
        }
        return true;
    }

    void validRows(const Matrix& m) {
        for (std::size_t i = 0; i < m.F.size(); ++i)
            for (std::size_t j = 0; j < m.F.size(); ++j) {
                const double f = m.F[i][j];
                if (!std::isfinite(f) || f < 0.0 || f > 1.0 || (i == j && f != 0.0)) {
                    fail(kValid, format("%s: F(%zu, %zu) = %.6g", m.scene.c_str(), i, j, f));
                    return;
                }
            }
        rows_checked_ += m.F.size();
        if (report_.properties[std::size_t(kValid)].outcome == Outcome::Fail) return;  // keep the failure's numbers
        report_.properties[std::size_t(kValid)].numbers =
            format("every F_ij finite, in [0, 1], F_ii = 0 (%zu rows over the check's scenes)", rows_checked_);
    }

    // `how`: what the rows are (a randomised kernel's are the means over the seeds).
    void rowSums(const Matrix& m, const char* how) {
        double worst = 0.0;
        std::size_t where = 0;
        for (std::size_t i = 0; i < m.F.size(); ++i) {
            double sum = 0.0;
            for (double f : m.F[i]) sum += f;
            if (std::abs(sum - 1.0) > worst) worst = std::abs(sum - 1.0), where = i;
        }
        const std::string numbers = format("closed unit box, %zu elements, %sworst |sum_j F_ij - 1| = %.3g (row %zu), allowed 0.01",
                                        m.F.size(), how, worst, where);
        if (worst > 0.01) fail(kRowSums, numbers);
        else note(kRowSums, numbers);
    }

    // Nothing to compare when no two surfaces exchange anything (every row 0): not judged, not PASS.
    void nothingExchanged(const char* scene) {
        report_.notRun(std::size_t(kReciprocity),
                       format("%s: no two surfaces exchange anything (every A_S F_ST = 0): nothing to compare", scene));
    }

    void reciprocity(const Matrix& m, const char* scene) {
        double worst = 0.0;
        std::string where;
        int compared = 0;
        for (std::size_t s = 0; s < m.total.size(); ++s)
            for (std::size_t t = 0; t < s; ++t) {
                const double a = m.total[s][t], b = m.total[t][s];
                const double scale = std::max(a, b);
                if (scale <= 0.0) continue;
                ++compared;
                const double rel = std::abs(a - b) / scale;
                if (rel > worst) worst = rel, where = format("A_S F_ST = %.6g, A_T F_TS = %.6g (surfaces %zu, %zu)", a, b, s, t);
            }
        if (compared == 0) return nothingExchanged(scene);
        const std::string numbers = format("%s: worst relative difference %.3g, allowed 0.02; %s", scene, worst, where.c_str());
        if (worst > 0.02) fail(kReciprocity, numbers);
        else note(kReciprocity, format("%s: worst relative difference %.3g (allowed 0.02)", scene, worst));
    }

    void analytic(Property p, double got, double exact, const char* what) {
        const double rel = std::abs(got - exact) / exact;
        const std::string numbers = format("%s = %.6g, exact %.6g (relative error %.3g, allowed 0.02; 25 elements a square)",
                                        what, got, exact, rel);
        if (rel > 0.02 && !randomised_) fail(p, numbers);
        else if (rel > 0.02) fail(p, numbers + "; a randomised kernel: see statistics for its mean over seeds");
        else note(p, numbers);
    }

    void blocker(const Matrix& m) {
        if (!occlusion_) {
            skip(kBlocker, "the kernel says it does not see occluders (accountsForOcclusion() is false)");
            return;
        }
        const double f = m.surfaceFormFactor(0, 1);
        const std::string numbers = format("F bottom -> top through a 1.6 x 1.6 plate = %.3g, exact 0", f);
        if (f > 1e-12) fail(kBlocker, numbers);
        else note(kBlocker, numbers);
    }

    void deterministic(const Matrix& reference) {
        Matrix one, two;
        if (!compute(parallelSquares(false), 0.2, spec_, 1, 1, one) || !compute(parallelSquares(false), 0.2, spec_, 1, 2, two)) return;
        for (const Matrix* m : {&one, &two})
            if (m->F != reference.F) {
                fail(kDeterministic, format("the rows differ between runs with seed 1 on %d thread(s) and on every core",
                                         m == &one ? 1 : 2));
                return;
            }
        note(kDeterministic, "the same rows on 1 and 2 threads and every core (seed 1)");
    }

    // A randomised kernel's surface totals over 8 seeds: their mean and standard deviation.
    struct Seeds {
        std::vector<Matrix> runs;
        // mean and standard deviation over the seeds of f(matrix)
        template <class F>
        std::pair<double, double> stats(F f) const {
            double mean = 0.0, var = 0.0;
            for (const Matrix& m : runs) mean += f(m) / double(runs.size());
            for (const Matrix& m : runs) var += (f(m) - mean) * (f(m) - mean) / double(runs.size() - 1);
            return {mean, std::sqrt(var)};
        }
    };
    // The seeds' rows averaged, F_ij over the runs: what a randomised kernel's row sums are judged on
    // (one seed's sum carries the estimate's noise; the property is about the F the kernel estimates).
    static Matrix meanRows(const Seeds& s) {
        Matrix mean = s.runs[0];
        for (std::size_t i = 0; i < mean.F.size(); ++i)
            for (std::size_t j = 0; j < mean.F.size(); ++j) {
                double sum = 0.0;
                for (const Matrix& m : s.runs) sum += m.F[i][j];
                mean.F[i][j] = sum / double(s.runs.size());
            }
        return mean;
    }
    bool seeds(const Scene& scene, double max_edge, const std::string& spec, Seeds& out, std::size_t count = 8) {
        out.runs.assign(count, Matrix{});
        for (std::uint64_t k = 0; k < count; ++k)
            if (!compute(scene, max_edge, spec, (k + 1) * 7919, 0, out.runs[k])) return false;
        return true;
    }

    // Mean within 4 standard errors of the mean (sd / sqrt(8)) plus 1% for what the mesh itself costs.
    void statisticalAnalytic(Property p, const Seeds& s, double exact, const char* what) {
        const auto [mean, sd] = s.stats([](const Matrix& m) { return m.surfaceFormFactor(0, 1); });
        const double se = sd / std::sqrt(8.0), allowed = 4.0 * se + 0.01 * exact;
        const std::string numbers = format("%s over 8 seeds: mean %.6g, exact %.6g, |difference| %.3g, allowed 4 standard "
                                        "errors (4 x %.3g) + 1%%", what, mean, exact, std::abs(mean - exact), se);
        if (std::abs(mean - exact) > allowed) fail(p, numbers);
        else note(p, numbers);
    }

    // A_S F_ST - A_T F_TS over 8 seeds: its mean within 4 standard errors + 2% of the larger side.
    void statisticalReciprocity(const Seeds& s, const char* scene) {
        const std::size_t surfaces = s.runs[0].total.size();
        double worst = -1.0;
        std::string where;
        int compared = 0;
        for (std::size_t a = 0; a < surfaces; ++a)
            for (std::size_t b = 0; b < a; ++b) {
                const auto [diff, sd] = s.stats([&](const Matrix& m) { return m.total[a][b] - m.total[b][a]; });
                const auto [side, side_sd] = s.stats([&](const Matrix& m) { return std::max(m.total[a][b], m.total[b][a]); });
                (void)side_sd;
                if (side <= 0.0) continue;
                ++compared;
                const double allowed = 4.0 * sd / std::sqrt(8.0) + 0.02 * side;
                if (std::abs(diff) / allowed > worst) {
                    worst = std::abs(diff) / allowed;
                    where = format("surfaces %zu, %zu: mean A_S F_ST - A_T F_TS = %.3g over 8 seeds, allowed 4 standard errors "
                                "+ 2%% = %.3g", a, b, diff, allowed);
                }
            }
        if (compared == 0) return nothingExchanged(scene);
        if (worst > 1.0) fail(kReciprocity, format("%s: %s", scene, where.c_str()));
        else note(kReciprocity, format("%s: worst %s", scene, where.c_str()));
    }

    // Randomised kernels: 4x the samples shrinking the spread by 2. The two spreads are estimated
    // from kSpreadSeeds seeds each, so their ratio scatters: for independent samples the ratio of
    // the variances is 1/4 times an F(n - 1, n - 1) variable, whose logarithm has standard
    // deviation sqrt(2 psi_1((n - 1) / 2)) (psi_1 the trigamma function). The check asks
    // ln(variance ratio) within 4 of those of ln(1/4): with 128 seeds the spread ratio x0.35 to
    // x0.71, which a correct kernel leaves once in 14,000 (computed from the F distribution);
    // 0.3 to 0.75 over 8 seeds failed a correct kernel one time in 4.
    static constexpr std::size_t kSpreadSeeds = 128;
    static double trigamma(double x) {
        double sum = 0.0;
        for (; x < 6.0; x += 1.0) sum += 1.0 / (x * x);  // psi_1(x) = 1/x^2 + psi_1(x + 1)
        const double r = 1.0 / (x * x);                  // then the asymptotic series
        return sum + 1.0 / x + r / 2.0 + r / x * (1.0 / 6.0 - r * (1.0 / 30.0 - r * (1.0 / 42.0 - r / 30.0)));
    }
    void statistics() {
        if (!randomised_) {
            skip(kStatistics, "deterministic: the rows do not change with the seed");
            return;
        }
        auto spread = [&](const std::string& spec, double& mean, double& sd) {
            Seeds s;
            if (!seeds(parallelSquares(false), 0.2, spec, s, kSpreadSeeds)) return false;
            std::tie(mean, sd) = s.stats([](const Matrix& m) { return m.surfaceFormFactor(0, 1); });
            return true;
        };
        double mean = 0.0, sd = 0.0;
        if (!spread(spec_, mean, sd)) return;
        if (!has_samples_) {
            note(kStatistics, format("parallel squares over %zu seeds: spread %.3g (no `samples` parameter to vary)",
                                     kSpreadSeeds, sd));
            return;
        }
        KernelChoice more = choice_;
        long samples = 0;
        for (auto& [k, v] : more.settings)
            if (k == "samples") samples = std::stol(v);
        if (!samples) samples = chooseKernel<FormFactorKernel>(spec_, "check").params.integer("samples");
        std::erase_if(more.settings, [](const auto& kv) { return kv.first == "samples"; });
        more.settings.emplace_back("samples", std::to_string(4 * samples));
        double mean4 = 0.0, sd4 = 0.0;
        if (!spread(more.str(), mean4, sd4)) return;
        const double ratio = sd > 0.0 ? sd4 / sd : 0.0;
        const double deviation = std::sqrt(2.0 * trigamma(double(kSpreadSeeds - 1) / 2.0));  // of ln(variance ratio)
        const double z = ratio > 0.0 ? (std::log(ratio * ratio) - std::log(0.25)) / deviation : -HUGE_VAL;
        const std::string spread_numbers =
            format("parallel squares over %zu seeds, 4x the samples (%ld -> %ld): spread %.3g -> %.3g (x%.2f, expected "
                   "x0.5: %.1f standard deviations of the log of the variance ratio from ln(1/4), allowed 4: x%.2f to x%.2f)",
                   kSpreadSeeds, samples, 4 * samples, sd, sd4, ratio, z, 0.5 * std::exp(-2.0 * deviation),
                   0.5 * std::exp(2.0 * deviation));
        if (sd > 0.0 && !(std::abs(z) <= 4.0)) fail(kStatistics, spread_numbers);
        else note(kStatistics, spread_numbers);
    }

    std::string spec_;
    KernelChoice choice_;
    bool has_samples_ = false, randomised_ = false, occlusion_ = false;
    std::size_t rows_checked_ = 0;
    CheckReport report_;
};

}  // namespace

CheckReport checkFormFactors(const std::string& spec) { return FormFactorChecker(spec).run(); }

}  // namespace rad::conformance
