// The solver conformance properties (conformance/solver_checks.h). Every expected value is
// computed here from the scene alone (closed forms, the direct solver's LU on the exact form
// factors), never taken from the kernel under check; the residual is recomputed from its B.
#include "conformance/solver_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <sstream>

#include <Eigen/Dense>

#include "core/driver.h"

namespace rad::conformance {
namespace {

// ---------------------------------------------------------------------------------------
// Scenes with known answers, built in code.

InputPolygon quad(const Vec3& o, const Vec3& u, const Vec3& v, int surface) {
    InputPolygon p;
    p.vertices = {o, o + u, o + u + v, o + v};  // faces along u x v
    p.surface = surface;
    p.where = {"check", 0};
    return p;
}

// The closed box [0,X]x[0,Y]x[0,Z], faces inward: floor, ceiling, wall_x0, wall_x1, wall_z0, wall_z1.
Scene closedBox(double rho, const Rgb& floor_emission, const Rgb& other_emission, const Vec3& size = Vec3(1.0)) {
    Scene scene;
    scene.name = "check_box";
    scene.path = "check_box (built by the check)";
    const char* names[] = {"floor", "ceiling", "wall_x0", "wall_x1", "wall_z0", "wall_z1"};
    for (int s = 0; s < 6; ++s) scene.surfaces.push_back({names[s], Rgb(rho), s == 0 ? floor_emission : other_emission});
    const double X = size.x, Y = size.y, Z = size.z;
    scene.polygons.push_back(quad({0, 0, 0}, {0, 0, Z}, {X, 0, 0}, 0));
    scene.polygons.push_back(quad({0, Y, 0}, {X, 0, 0}, {0, 0, Z}, 1));
    scene.polygons.push_back(quad({0, 0, 0}, {0, Y, 0}, {0, 0, Z}, 2));
    scene.polygons.push_back(quad({X, 0, 0}, {0, 0, Z}, {0, Y, 0}, 3));
    scene.polygons.push_back(quad({0, 0, 0}, {X, 0, 0}, {0, Y, 0}, 4));
    scene.polygons.push_back(quad({0, 0, Z}, {0, Y, 0}, {X, 0, 0}, 5));
    return scene;
}

// Two directly opposed parallel rectangles a x b at distance c (Howell's catalogue, C-11).
double opposedRectangles(double a, double b, double c) {
    const double X = a / c, Y = b / c;
    const double x1 = 1.0 + X * X, y1 = 1.0 + Y * Y;
    return 2.0 / (std::numbers::pi * X * Y) *
           (std::log(std::sqrt(x1 * y1 / (x1 + Y * Y))) + X * std::sqrt(y1) * std::atan(X / std::sqrt(y1)) +
            Y * std::sqrt(x1) * std::atan(Y / std::sqrt(x1)) - X * std::atan(X) - Y * std::atan(Y));
}

// The unit cube with an emitting floor (E = 1) and reflectance rho: by symmetry three unknowns,
// floor f, ceiling c and the four walls w, with F_opposite = C-11 and F_adjacent = (1 - F_op) / 4:
//   f = 1 + rho (F_op c + 4 F_adj w)
//   c =     rho (F_op f + 4 F_adj w)
//   w =     rho (F_adj f + F_adj c + F_op w + 2 F_adj w)
std::array<double, 3> cubeRoomSolution(double rho) {
    const double op = opposedRectangles(1.0, 1.0, 1.0), adj = (1.0 - op) / 4.0;
    double A[3][4] = {{1.0, -rho * op, -4.0 * rho * adj, 1.0},
                      {-rho * op, 1.0, -4.0 * rho * adj, 0.0},
                      {-rho * adj, -rho * adj, 1.0 - rho * (op + 2.0 * adj), 0.0}};
    for (int k = 0; k < 3; ++k)  // Gauss elimination (the matrix is diagonally dominant)
        for (int r = 0; r < 3; ++r)
            if (r != k) {
                const double m = A[r][k] / A[k][k];
                for (int c = 0; c < 4; ++c) A[r][c] -= m * A[k][c];
            }
    return {A[0][3] / A[0][0], A[1][3] / A[1][1], A[2][3] / A[2][2]};
}

// sum_i A_i sum_c |v_ic| / sum_i A_i sum_c E_ic: the residual's norm (README).
double relativeL1(const Mesh& mesh, const std::vector<Rgb>& v) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        num += e.area * (std::abs(v[i].r) + std::abs(v[i].g) + std::abs(v[i].b));
        den += e.area * (e.emission.r + e.emission.g + e.emission.b);
    }
    return den > 0.0 ? num / den : 0.0;
}

// sum_i A_i B_i (one channel).
double totalPower(const Mesh& mesh, const std::vector<Rgb>& b, int c) {
    double p = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) p += mesh.elements[i].area * b[i][c];
    return p;
}

// The area-weighted mean of each surface.
std::vector<Rgb> surfaceMeans(const Mesh& mesh, const std::vector<Rgb>& b) {
    std::vector<Rgb> sum(mesh.surfaces.size(), Rgb(0.0));
    std::vector<double> area(mesh.surfaces.size(), 0.0);
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const auto s = std::size_t(mesh.elements[i].surface);
        sum[s] += mesh.elements[i].area * b[i];
        area[s] += mesh.elements[i].area;
    }
    for (std::size_t s = 0; s < sum.size(); ++s)
        if (area[s] > 0.0) sum[s] /= area[s];
    return sum;
}

// A solver with elements of its own (hierarchical: the leaves of its quadtrees) computes its own
// form factors too; the check holds them to 1% (a row-sum error delta moves B by up to
// rho delta / (1 - rho) relative), where the solvers on the check's exact F are held to its 1e-6.
constexpr double kOwnFormFactorError = 1e-2;

// One solve of the kernel under check.
struct Run {
    std::unique_ptr<Driver> driver;
    SolveSummary summary;
    std::shared_ptr<const Snapshot> last;
    std::string failure;  // the exception's message when the solve threw
    bool ok() const { return failure.empty() && last; }
    const Mesh& mesh() const { return *last->mesh; }
    const std::vector<Rgb>& b() const { return last->radiosity; }
    const std::vector<Rgb>& se() const { return last->standard_error; }
    // The solution lives on elements of the solver's own (SolverState::mesh).
    bool ownMesh() const { return last->mesh.get() != driver->sharedMesh().get(); }
};

const char* kMeaning[] = {
    // furnace
    "In a closed box where every surface emits E and reflects rho, B = E + rho B on every element, so B = E / (1 - rho); "
    "a kernel that forgets rho (B = E + F B) or drops E fails it, and one that stops on a small change of B at rho 0.97.",
    // cube room
    "The unit cube with an emitting floor has a closed-form solution from the exact form factors of opposite and "
    "adjacent squares; a kernel that writes B into the wrong element, or mixes up the channels, gets walls or ceiling wrong.",
    // agrees with direct
    "A solution whose residual is r lies within |r| / (1 - rho_max) of the exact one (the direct solver's LU); a kernel "
    "that uses one channel's rho for all three, or whose B is not the B its residual belongs to, breaks the bound, and one "
    "that gathers F_ji instead of F_ij (the room's elements differ in area, so F is not symmetric) solves another system.",
    // energy identity
    "In a closed room with one reflectance every watt emitted is reflected with probability rho, so sum A B = "
    "sum A E / (1 - rho); losing power (a skipped row, a missing area weight) or making it (gathering twice) breaks it.",
    // residual truthful
    "The driver stops when the residual the kernel reports falls below the tolerance, so it must be E + rho F B - B of "
    "the B it returns (of B - dB for a shooting solver); a residual of the previous iteration, one without rho, or one never updated stops the run wrongly.",
    // converges
    "Jacobi needs about ln(tol) / ln(rho) sweeps (N steps each for row or shooting steps), so a correct iteration "
    "reaches the tolerance well within 4 N times that; a kernel that leaves B unchanged, or whose residual never falls, runs to the cap.",
    // no NaN
    "Every radiosity is a finite, non-negative power per area; dividing by a zero area or sum, reading past the end of "
    "a row, or an uninitialised value gives NaN or negative numbers.",
    // deterministic
    "The same seed must give the same numbers on any thread count, so that a run can be repeated; a random generator "
    "shared between threads, or a parallel sum whose order depends on scheduling, breaks it.",
};
enum Property { kFurnace, kCubeRoom, kDirect, kEnergy, kResidual, kConverges, kNoNan, kDeterministic, kCount };
const char* kNames[] = {"furnace", "cube room", "agrees with direct", "energy identity",
                        "residual truthful", "converges", "no NaN", "deterministic"};

class SolverChecker {
public:
    SolverChecker(const std::string& spec, const CheckOptions& options) : options_(options) {
        const StageChoice<Solver> choice = chooseKernel<Solver>(spec, "check");  // UserError for a bad spec
        entry_ = choice.entry;
        choice_ = parseKernelChoice(spec);
        for (const ParamSpec& p : entry_->params) {
            has_tolerance_ |= p.name == "tolerance";
            has_max_iterations_ |= p.name == "max_iterations";
        }
        stochastic_ = entry_->traits.error_model == ErrorModel::Stochastic;
        report_.stage = "solver";
        report_.spec = spec;
        for (int p = 0; p < kCount; ++p) report_.properties.push_back({kNames[p], Outcome::Pass, "", kMeaning[p]});
    }

    CheckReport run() {
        progress("furnace", 0.0);
        furnace();
        progress("cube room", 0.2);
        cubeRoom();
        progress("agrees with direct", 0.35);
        agreesWithDirect();
        progress("energy identity", 0.6);
        energyIdentity();
        progress("deterministic", 0.75);
        deterministic();
        converges();
        PropertyResult& nan = result(kNoNan);
        if (nan_failures_.empty() && completed_ == 0) {
            nan.outcome = Outcome::NotRun;
            nan.numbers = "no solve of the kernel completed: " + first_throw_;
        } else if (nan_failures_.empty()) {
            nan.numbers = format("every B of the %d runs finite and >= 0 (smallest %.3g)", runs_, smallest_b_);
        } else {
            nan.outcome = Outcome::Fail;
            nan.numbers = nan_failures_.front() + (nan_failures_.size() > 1 ? format(" (and %zu more)", nan_failures_.size() - 1) : "");
        }
        progress("done", 1.0);
        return report_;
    }

private:
    PropertyResult& result(Property p) { return report_.properties[std::size_t(p)]; }
    // The first failure is told in full, the others counted.
    void fail(Property p, const std::string& numbers) {
        PropertyResult& r = result(p);
        if (r.outcome != Outcome::Fail) {
            r.outcome = Outcome::Fail;
            r.numbers = numbers;
            first_failure_[p] = numbers;
            more_failures_[p] = 0;
            return;
        }
        ++more_failures_[p];
        r.numbers = first_failure_[p] + format(" (and %d more run%s failing)", more_failures_[p], more_failures_[p] > 1 ? "s" : "");
    }
    void pass(Property p, const std::string& numbers) {
        PropertyResult& r = result(p);
        if (r.outcome != Outcome::Pass) return;
        if (!r.numbers.empty()) r.numbers += "; ";
        r.numbers += numbers;
    }
    void skip(Property p, const std::string& why) {
        PropertyResult& r = result(p);
        r.outcome = Outcome::Skip;
        r.numbers = why;
    }
    void notRun(Property p, const std::string& why) { report_.notRun(std::size_t(p), why); }
    void inconclusive(Property p, const std::string& numbers) { report_.inconclusive(std::size_t(p), numbers); }
    void progress(const std::string& what, double fraction) const {
        if (options_.progress) options_.progress(what, fraction);
    }

    // The kernel's spec with the check's tolerance and iteration cap (where it has them).
    std::string specFor(double tolerance, long cap) const {
        KernelChoice c = choice_;
        if (!stochastic_) {
            std::erase_if(c.settings, [](const auto& kv) { return kv.first == "tolerance" || kv.first == "max_iterations"; });
            char text[64];
            std::snprintf(text, sizeof text, "%.17g", tolerance);
            if (has_tolerance_) c.settings.emplace_back("tolerance", text);
            if (has_max_iterations_) c.settings.emplace_back("max_iterations", std::to_string(cap));
        }
        return c.str();
    }
    // Iterations a correct iteration needs at most: 4 N ln(tol) / ln(rho) (Jacobi's rate).
    static long capFor(std::size_t n, double tolerance, double rho) {
        const double sweeps = std::ceil(std::log(tolerance) / std::log(rho));
        return std::max<long>(100, long(4.0 * double(n) * sweeps));
    }

    Run solve(const Scene& scene, const std::string& mesher, const std::string& solver, int threads = 0,
              long snapshot_every = 1 << 20, bool under_check = true) {
        Run run;
        DriverOptions options;
        options.seed = options_.seed;
        options.threads = threads;
        options.snapshot_every = snapshot_every;
        run.driver = std::make_unique<Driver>(std::make_shared<Scene>(scene), options, RunContext{});
        run.driver->setMesher(chooseKernel<Mesher>(mesher, "check"));
        run.driver->setFormFactors(chooseKernel<FormFactorKernel>("exact", "check"));
        run.driver->setSolver(chooseKernel<Solver>(solver, "check"));
        ++runs_;
        try {
            run.summary = run.driver->solve();
            run.last = run.driver->latest();
        } catch (const NumericalError& e) {
            run.failure = e.what();
            if (run.failure.find("finite") != std::string::npos) nan_failures_.push_back(run.failure);
            if (under_check && first_throw_.empty()) first_throw_ = run.failure;
            return run;
        } catch (const std::exception& e) {
            run.failure = std::string("the solve threw: ") + e.what();
            if (under_check && first_throw_.empty()) first_throw_ = run.failure;
            return run;
        }
        if (under_check) ++completed_;
        if (!run.last) {
            run.failure = "the solve published no snapshot";
            return run;
        }
        for (std::size_t i = 0; i < run.b().size(); ++i)
            for (int c = 0; c < 3; ++c) {
                const double v = run.b()[i][c];
                if (!std::isfinite(v) || v < -1e-12) {
                    nan_failures_.push_back(format("B[%zu] channel %d = %.6g (%s)", i, c, v, scene.name.c_str()));
                    return run;
                }
                smallest_b_ = std::min(smallest_b_, v);
            }
        if (run.b().size() != run.mesh().size())
            run.failure = format("the solver returned %zu values for %zu elements", run.b().size(), run.mesh().size());
        else if (under_check && stochastic_ && run.se().size() != run.b().size())
            run.failure = "a stochastic solver must report a standard error per element (SolverState::standard_error)";
        return run;
    }

    // The bias a stochastic solver's unshot power leaves: relative r moves B_i by at most
    // r sum A E / ((1 - rho_max) A_i); r is its final residual, or its burn-in if larger.
    double stochasticBias(const Run& run, double rho_max, double area) const {
        const Params& params = run.driver->solver().params;
        const double r = std::max(params.values().count("burn_in") ? params.real("burn_in") : 0.0, run.summary.residual);
        double emitted = 0.0;
        for (const Element& e : run.mesh().elements) emitted += e.area * std::max({e.emission.r, e.emission.g, e.emission.b});
        return 1.01 * r * emitted / ((1.0 - rho_max) * area);
    }

    // Each value (per element, or per surface on a solver's own mesh) against `expected`
    // (per element of the input mesh, or per surface): the worst excess over what is allowed.
    struct Comparison {
        double worst_relative = 0.0;  // |got - expected| / expected, worst
        double worst_excess = -1.0;   // |got - expected| / allowed, worst (> 1: fails)
        std::string where;
    };
    Comparison compare(const Run& run, const std::vector<Rgb>& expected_per_surface, double relative, double rho_max,
                       const std::vector<Rgb>* expected_per_element = nullptr) const {
        Comparison out;
        const Mesh& mesh = run.mesh();
        auto judge = [&](double got, double expected, double allowed, const std::string& where) {
            const double error = std::abs(got - expected);
            const double rel = error / std::max(std::abs(expected), 1e-300);
            out.worst_relative = std::max(out.worst_relative, rel);
            if (error / allowed > out.worst_excess) {
                out.worst_excess = error / allowed;
                out.where = where + format(": %.9g, expected %.9g", got, expected);
            }
        };
        const bool per_surface = run.ownMesh() || !expected_per_element;
        if (per_surface && run.ownMesh()) {
            const std::vector<Rgb> means = surfaceMeans(mesh, run.b());
            std::vector<double> area(mesh.surfaces.size(), 0.0);
            std::vector<Rgb> variance(mesh.surfaces.size(), Rgb(0.0));  // of a surface mean
            for (std::size_t i = 0; i < mesh.size(); ++i) area[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area;
            if (stochastic_)
                for (std::size_t i = 0; i < mesh.size(); ++i) {
                    const auto s = std::size_t(mesh.elements[i].surface);
                    const Rgb w = mesh.elements[i].area * run.se()[i] / area[s];
                    variance[s] += w * w;
                }
            const double own = kOwnFormFactorError * rho_max / (1.0 - rho_max);
            for (std::size_t s = 0; s < means.size(); ++s)
                for (int c = 0; c < 3; ++c) {
                    const double expected = expected_per_surface[s][c];
                    double allowed = (relative + own) * std::abs(expected) + 1e-12;
                    if (stochastic_) allowed += 5.0 * std::sqrt(variance[s][c]) + stochasticBias(run, rho_max, area[s]);
                    judge(means[s][c], expected, allowed, "surface " + mesh.surfaces[s].name);
                }
            return out;
        }
        for (std::size_t i = 0; i < mesh.size(); ++i)
            for (int c = 0; c < 3; ++c) {
                const double expected = expected_per_element ? (*expected_per_element)[i][c]
                                                             : expected_per_surface[std::size_t(mesh.elements[i].surface)][c];
                double allowed = relative * std::abs(expected) + 1e-12;
                if (stochastic_) allowed += 5.0 * run.se()[i][c] + stochasticBias(run, rho_max, mesh.elements[i].area);
                judge(run.b()[i][c], expected, allowed, format("element %zu (%s) channel %d", i,
                                                             mesh.surfaces[std::size_t(mesh.elements[i].surface)].name.c_str(), c));
            }
        return out;
    }

    void noteConvergence(const Run& run, const std::string& where) {
        if (stochastic_ || entry_->traits.direct) return;
        ++judged_convergence_;
        worst_iterations_ = std::max(worst_iterations_, run.summary.iterations);
        if (!run.summary.converged)
            fail(kConverges, format("%s: not converged after %ld iterations (cap %ld), residual %.3g > tolerance %.3g",
                                 where.c_str(), run.summary.iterations, run.summary.max_iterations, run.summary.residual,
                                 run.summary.tolerance));
    }

    // ---------------------------------------------------------------------------------
    void furnace() {
        const double allowed = stochastic_ ? 0.0 : 1e-6;
        // rho with 1 / (1 - rho) not an integer: a kernel that forgets rho steps B = E + F B
        // through E, 2E, 3E, ..., and would stop exactly on an integer E / (1 - rho) (its residual
        // E + rho F B - B is zero there) and pass by luck. rho 0.97 (B = 33.3, about 600 Jacobi
        // sweeps), on the 6 faces only: close to 1, where a kernel that stops on a small change
        // of B (rather than on its residual) stops far from the solution.
        for (double rho : {0.6, 0.85, 0.97}) {
            const Scene scene = closedBox(rho, Rgb(1.0), Rgb(1.0));
            for (const char* mesher : {"none", "uniform:max_edge=0.5"}) {
                if (rho == 0.97 && std::string(mesher) != "none") continue;
                const std::size_t n = std::string(mesher) == "none" ? 6 : 24;
                // |B - B*| <= |r| / (1 - rho): a tolerance of 1e-6 (1 - rho) / 2 gives 1e-6 / 2.
                const double tolerance = 0.5e-6 * (1.0 - rho);
                Run run = solve(scene, mesher, specFor(tolerance, capFor(n, tolerance, rho)));
                const std::string where = format("rho %.2g, mesher %s", rho, mesher);
                if (!run.ok()) {
                    fail(kFurnace, where + ": " + run.failure);
                    continue;
                }
                noteConvergence(run, where);
                const std::vector<Rgb> expected(6, Rgb(1.0 / (1.0 - rho)));  // B = E / (1 - rho)
                const Comparison c = compare(run, expected, allowed, rho);
                const char* extra = stochastic_ ? " + 5 standard errors + bias"
                                    : run.ownMesh() ? " + 1% rho / (1 - rho) for the solver's own form factors; surface means" : "";
                if (c.worst_excess > 1.0)
                    fail(kFurnace, format("%s: %s (relative error %.3g, allowed %.3g%s)", where.c_str(), c.where.c_str(),
                                       c.worst_relative, allowed, extra));
                else if (rho == 0.85 && std::string(mesher) != "none")
                    pass(kFurnace, format("%s = %.9g, expected E / (1 - rho) = %.9g (rho 0.85, %zu elements); worst relative "
                                       "error %.3g here, every one of the 5 runs (rho 0.6, 0.85, 0.97) within %.3g%s",
                                       run.ownMesh() ? "the floor's mean B" : "B of element 0",
                                       run.ownMesh() ? surfaceMeans(run.mesh(), run.b())[0].r : run.b()[0].r,
                                       1.0 / (1.0 - rho), run.mesh().size(), c.worst_relative, allowed, extra));
            }
        }
    }

    void cubeRoom() {
        for (double rho : {0.5, 0.9}) {
            const auto exact = cubeRoomSolution(rho);  // floor, ceiling, wall
            const double tolerance = 1e-11;
            Run run = solve(closedBox(rho, Rgb(1.0), Rgb(0.0)), "none", specFor(tolerance, capFor(6, tolerance, rho)));
            const std::string where = format("rho %.2g", rho);
            if (!run.ok()) {
                fail(kCubeRoom, where + ": " + run.failure);
                continue;
            }
            noteConvergence(run, "cube room " + where);
            std::vector<Rgb> expected = {Rgb(exact[0]), Rgb(exact[1]), Rgb(exact[2]), Rgb(exact[2]), Rgb(exact[2]), Rgb(exact[2])};
            // The exact kernel's form factors are good to 1e-6 relative: B to about that over 1 - rho.
            double allowed = 1e-6 / (1.0 - rho);
            if (run.ownMesh()) {
                // Its own elements are finer than one per face, so the one-patch closed form does not
                // apply: the surface means of a direct solve on a fine mesh (0.1: within 0.2% of the
                // continuous solution) do.
                Run fine = solve(closedBox(rho, Rgb(1.0), Rgb(0.0)), "uniform:max_edge=0.1", "direct", 0, 1 << 20, false);
                if (!fine.ok()) {
                    fail(kCubeRoom, where + ": the fine direct reference failed: " + fine.failure);
                    continue;
                }
                expected = surfaceMeans(fine.mesh(), fine.b());
                allowed = 2e-3;
            }
            const Comparison c = compare(run, expected, allowed, rho);
            if (c.worst_excess > 1.0)
                fail(kCubeRoom, format("%s: %s (relative error %.3g, allowed %.3g%s)", where.c_str(), c.where.c_str(),
                                    c.worst_relative, allowed,
                                    run.ownMesh() ? " + 1% rho / (1 - rho) for the solver's own form factors; surface means" : ""));
            else
                pass(kCubeRoom, format("rho %.2g: floor %.9g, ceiling %.9g, walls %.9g (%s), worst relative error %.3g", rho,
                                    expected[0].r, expected[1].r, expected[2].r,
                                    run.ownMesh() ? "surface means of a direct solve at max_edge 0.1" : "closed form",
                                    c.worst_relative));
        }
    }

    // The uneven coloured room of the agreement and residual properties: 2 x 1 x 1.1, meshed at
    // 0.5 into 52 elements of unequal areas (0.183 on the floor, ceiling and the x walls, 0.25 on
    // the z walls), so that F is not symmetric (A_i F_ij = A_j F_ji) and a gather of F_ji instead
    // of F_ij converges to another solution; one wall black (rho = 0), where a kernel that divides
    // by rho makes NaN.
    static Scene unevenRoom() {
        Scene scene = closedBox(0.5, Rgb(0.0), Rgb(0.0), Vec3(2.0, 1.0, 1.1));
        scene.name = "uneven_room";
        scene.surfaces[1].emitted_radiosity = Rgb(3.0, 2.0, 1.0);
        scene.surfaces[2].reflectance = Rgb(0.8, 0.1, 0.1);
        scene.surfaces[3].reflectance = Rgb(0.1, 0.7, 0.1);
        scene.surfaces[4].reflectance = Rgb(0.0);
        return scene;
    }

    // The solution of B = E + rho G B by LU, with G = F or its transpose: the direct reference
    // computed here, and what a kernel gathering column i (F_ji) instead of row i converges to.
    static std::vector<Rgb> solveDense(const Mesh& mesh, const std::vector<std::vector<double>>& F, bool transposed) {
        const auto n = Eigen::Index(mesh.size());
        std::vector<Rgb> b(mesh.size());
        for (int c = 0; c < 3; ++c) {
            Eigen::MatrixXd A(n, n);
            Eigen::VectorXd e(n);
            for (Eigen::Index i = 0; i < n; ++i) {
                const Element& el = mesh.elements[std::size_t(i)];
                e[i] = el.emission[c];
                for (Eigen::Index j = 0; j < n; ++j)
                    A(i, j) = (i == j ? 1.0 : 0.0) -
                              el.reflectance[c] * (transposed ? F[std::size_t(j)][std::size_t(i)] : F[std::size_t(i)][std::size_t(j)]);
            }
            const Eigen::VectorXd x = A.partialPivLu().solve(e);  // (I - rho G) B = E
            for (Eigen::Index i = 0; i < n; ++i) b[std::size_t(i)][c] = x[i];
        }
        return b;
    }

    // r = E + rho G B - B with G = F (gathering) or G_ij = A_j F_ji / A_i (shooting: the shooter's rows).
    std::vector<Rgb> residualOf(const Mesh& mesh, const std::vector<std::vector<double>>& F, const std::vector<Rgb>& b) const {
        const std::size_t n = mesh.size();
        const bool shoots = entry_->traits.shoots;
        std::vector<Rgb> r(n);
        for (std::size_t i = 0; i < n; ++i) {
            Rgb gathered(0.0);
            for (std::size_t j = 0; j < n; ++j) {
                const double g = shoots ? mesh.elements[j].area * F[j][i] / mesh.elements[i].area : F[i][j];
                gathered += g * b[j];
            }
            r[i] = mesh.elements[i].emission + mesh.elements[i].reflectance * gathered - b[i];
        }
        return r;
    }

    void agreesWithDirect() {
        const Scene scene = unevenRoom();
        const char* mesher = "uniform:max_edge=0.5";
        const double rho_max = 0.8;
        Run reference = solve(scene, mesher, "direct", 0, 1 << 20, false);
        if (!reference.ok()) {
            fail(kDirect, "the direct reference failed: " + reference.failure);
            return;
        }
        const Mesh& mesh = reference.driver->mesh();
        const std::size_t n = mesh.size();
        std::vector<std::vector<double>> F(n, std::vector<double>(n));
        FormFactorMatrix& matrix = reference.driver->formFactors();
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = 0; j < n; ++j) F[i][j] = matrix.at(i, j);

        const double tolerance = 1e-9;
        Run run = solve(scene, mesher, specFor(tolerance, capFor(n, tolerance, rho_max)), 0, 1);  // every snapshot
        if (!run.ok()) {
            fail(kDirect, run.failure);
            notRun(kResidual, "the solve of the uneven room threw: " + run.failure);
            return;
        }
        noteConvergence(run, "uneven room");
        const std::vector<Rgb>& expected = reference.b();
        if (run.ownMesh()) {
            // The solution is on the solver's own elements: surface means, within the reported
            // residual's bound plus 1% for the solver's own approximation of F.
            const double bound = run.summary.residual / (1.0 - rho_max) + 1e-2;
            const Comparison c = compare(run, surfaceMeans(mesh, expected), bound, rho_max);
            if (c.worst_excess > 1.0)
                fail(kDirect, format("%s (relative %.3g, allowed %.3g: per-surface means, the solver has its own elements)",
                                  c.where.c_str(), c.worst_relative, bound));
            else if (bound >= 1.0)
                inconclusive(kDirect, format("worst relative difference %.3g, allowed %.3g: a bound of 100%% or more of the "
                                          "direct solution (per-surface means, the solver has its own elements)",
                                          c.worst_relative, bound));
            else
                pass(kDirect, format("per-surface means (the solver has its own elements): worst relative difference %.3g, "
                                  "allowed |r| / (1 - rho_max) + 1%% = %.3g", c.worst_relative, bound));
            skip(kResidual, "the solution lives on the solver's own elements; the check's F belongs to the input mesh");
            return;
        }
        if (stochastic_) {
            const Comparison c = compare(run, {}, 0.0, rho_max, &expected);
            if (c.worst_excess > 1.0)
                fail(kDirect, format("%s (%.3g of the allowed 5 standard errors + bias)", c.where.c_str(), c.worst_excess));
            else
                pass(kDirect, format("every element within %.3g of its allowed 5 standard errors + bias of the direct solution",
                                  c.worst_excess));
            skip(kResidual, "a stochastic solver's residual is its own estimate; its standard errors are judged instead");
            return;
        }
        // |B - B*| <= |r| / (1 - rho_max), in the area-weighted L1 norm relative to sum A E.
        const double r = relativeL1(mesh, residualOf(mesh, F, run.b()));
        std::vector<Rgb> difference(n);
        for (std::size_t i = 0; i < n; ++i) difference[i] = run.b()[i] - expected[i];
        const double error = relativeL1(mesh, difference);
        // A shooting solver solves with the shooter's rows A_j F_ji / A_i, the direct one with F_ij: the
        // exact kernel's reciprocity (1e-6 relative) moves the solution by up to rho 1e-6 / (1 - rho).
        const double reciprocity = entry_->traits.shoots ? 1e-6 * rho_max / (1.0 - rho_max) : 0.0;
        const double bound = r / (1.0 - rho_max) * 1.01 + reciprocity;
        // What a run converged to the check's tolerance must meet, and the direct solution's own size:
        // a bound as large as the solution allows anything from 0 to twice it, and tells nothing.
        const double converged_bound = tolerance / (1.0 - rho_max) * 1.01 + reciprocity;
        const double size = relativeL1(mesh, expected);
        // The solution of the transposed system, B = E + rho F^T B (the elements' areas differ, so F^T != F).
        const std::vector<Rgb> transposed = solveDense(mesh, F, true);
        for (std::size_t i = 0; i < n; ++i) difference[i] = run.b()[i] - transposed[i];
        const double transposed_error = relativeL1(mesh, difference);
        if (error > converged_bound && transposed_error < 0.1 * error)
            fail(kDirect, format("|B - B_direct| = %.3g, but |B - B_T| = %.3g, B_T the solution of B = E + rho F^T B: the "
                              "kernel gathers F_ji (column i of F) where B_i needs F_ij (row i: F.row(i)[j]); the two "
                              "differ when the elements' areas do (A_i F_ij = A_j F_ji; %zu elements)",
                              error, transposed_error, n));
        else if (error > bound)
            fail(kDirect, format("|B - B_direct| = %.3g > |r| / (1 - rho_max) = %.3g (r = %.3g recomputed, rho_max %.2g, %zu elements)",
                              error, bound, r, rho_max, n));
        else if (bound >= size)
            inconclusive(kDirect, format("|B - B_direct| = %.3g <= |r| / (1 - rho_max) = %.3g, but |B_direct| = %.3g "
                                      "(r = %.3g recomputed; a run converged to the tolerance %.3g is held to %.3g)",
                                      error, bound, size, r, tolerance, converged_bound));
        else
            pass(kDirect, format("|B - B_direct| = %.3g <= |r| / (1 - rho_max) = %.3g (r = %.3g recomputed, %zu elements)", error,
                              bound, r, n));

        // Every snapshot's reported residual against the one recomputed from its B.
        double worst = 0.0;
        std::string worst_where;
        const auto history = run.driver->history();
        // A shooting solver's residual is that of its shot solution S = B - dB (the light it
        // has not shot yet is not part of S): recomputed from S where it keeps dB.
        const bool of_shot = entry_->traits.shoots;
        for (const auto& snapshot : history) {
            std::vector<Rgb> solution = snapshot->radiosity;
            if (of_shot && snapshot->unshot.size() == solution.size())
                for (std::size_t i = 0; i < n; ++i) solution[i] -= snapshot->unshot[i];
            const double recomputed = relativeL1(mesh, residualOf(mesh, F, solution));
            const double discrepancy = std::abs(snapshot->residual - recomputed) / std::max(recomputed, 1e-12);
            if (discrepancy > worst) {
                worst = discrepancy;
                worst_where = format("iteration %ld: reported %.6g, recomputed %.6g", snapshot->iteration, snapshot->residual, recomputed);
            }
        }
        const double allowed = 1e-3;
        if (worst > allowed)
            fail(kResidual, format("%s (relative discrepancy %.3g, allowed %.3g)", worst_where.c_str(), worst, allowed));
        else
            pass(kResidual, format("%zu iterations: reported and recomputed residuals%s agree within %.3g relative (allowed %.3g)",
                                history.size(), of_shot ? " (of the shot solution B - dB)" : "", worst, allowed));
    }

    void energyIdentity() {
        const double rho = 0.7;
        Scene scene = closedBox(rho, Rgb(0.0), Rgb(0.0), Vec3(1.0, 2.0, 3.0));
        scene.surfaces[4].emitted_radiosity = Rgb(1.0, 0.5, 0.25);
        const double tolerance = 1e-10;
        Run run = solve(scene, "uniform:max_edge=0.6", specFor(tolerance, capFor(76, tolerance, rho)));
        if (!run.ok()) {
            fail(kEnergy, run.failure);
            return;
        }
        noteConvergence(run, "energy room");
        const Mesh& mesh = run.mesh();
        std::vector<Rgb> emission;
        for (const Element& e : mesh.elements) emission.push_back(e.emission);
        double worst = 0.0, worst_allowed = 0.0, worst_got = 0.0, worst_expected = 0.0;
        double widest_relative = 0.0;  // the widest allowance, relative to the value it bounds
        const double emitted_all = totalPower(mesh, emission, 0) + totalPower(mesh, emission, 1) + totalPower(mesh, emission, 2);
        for (int c = 0; c < 3; ++c) {
            const double emitted = totalPower(mesh, emission, c);
            const double expected = emitted / (1.0 - rho);  // sum A B = sum A E / (1 - rho)
            const double got = totalPower(mesh, run.b(), c);
            // The residual's bound on B, sum_i A_i sum_c |B - B*| <= r sum A E (all channels) / (1 - rho)
            // (r the reported residual, checked by "residual truthful"), and the exact kernel's
            // row sums (1e-6 relative) moving B* by rho 1e-6 / (1 - rho).
            double allowed = 1.01 * std::max(run.summary.residual, 1e-15) * emitted_all / (1.0 - rho) + 1e-6 / (1.0 - rho) * expected;
            if (run.ownMesh()) allowed += kOwnFormFactorError * rho / (1.0 - rho) * expected;
            if (stochastic_) {
                double variance = 0.0;
                for (std::size_t i = 0; i < mesh.size(); ++i) variance += std::pow(mesh.elements[i].area * run.se()[i][c], 2);
                allowed = 1e-6 * expected + 5.0 * std::sqrt(variance) + stochasticBias(run, rho, 1.0);
            }
            if (std::abs(got - expected) / allowed > worst) {
                worst = std::abs(got - expected) / allowed;
                worst_allowed = allowed, worst_got = got, worst_expected = expected;
            }
            widest_relative = std::max(widest_relative, allowed / expected);
        }
        const std::string numbers = format("sum A B = %.9g, sum A E / (1 - rho) = %.9g (worst channel; allowed +- %.3g, %zu elements)",
                                        worst_got, worst_expected, worst_allowed, mesh.size());
        if (worst > 1.0) fail(kEnergy, numbers);
        else if (widest_relative >= 1.0)
            inconclusive(kEnergy, numbers + format("; a channel's allowance is %.3g times its sum A E / (1 - rho)", widest_relative));
        else pass(kEnergy, numbers);
    }

    void deterministic() {
        const Scene scene = unevenRoom();
        const std::string spec = specFor(1e-6, capFor(52, 1e-6, 0.8));
        Run one = solve(scene, "uniform:max_edge=0.5", spec, 1);
        Run two = solve(scene, "uniform:max_edge=0.5", spec, 2);
        Run again = solve(scene, "uniform:max_edge=0.5", spec, 2);
        if (!one.ok() || !two.ok() || !again.ok()) {
            fail(kDeterministic, "a solve failed: " + (one.ok() ? two.ok() ? again.failure : two.failure : one.failure));
            return;
        }
        for (const auto& [other, label] : {std::pair{&two, "2 threads"}, std::pair{&again, "2 threads again"}}) {
            if (other->b().size() != one.b().size()) {
                fail(kDeterministic, format("%zu values on 1 thread, %zu on %s", one.b().size(), other->b().size(), label));
                return;
            }
            for (std::size_t i = 0; i < one.b().size(); ++i)
                if (one.b()[i] != other->b()[i]) {
                    fail(kDeterministic, format("element %zu: %.17g on 1 thread, %.17g on %s (seed %llu)", i, one.b()[i].r,
                                             other->b()[i].r, label, (unsigned long long)options_.seed));
                    return;
                }
        }
        pass(kDeterministic, format("identical B on 1 and 2 threads and on a second run (%zu elements, seed %llu)",
                                 one.b().size(), (unsigned long long)options_.seed));
    }

    // Converges: summarised from every run above (noteConvergence).
    void converges() {
        if (stochastic_) skip(kConverges, "a stochastic solver stops on its own noise estimate; its standard errors are judged");
        else if (entry_->traits.direct) pass(kConverges, "a direct solver: one step");
        else if (judged_convergence_ == 0) notRun(kConverges, "no solve of the kernel completed: " + first_throw_);
        else pass(kConverges, format("every run reached its tolerance; the slowest took %ld iterations", worst_iterations_));
    }

    CheckOptions options_;
    const KernelEntry<Solver>* entry_ = nullptr;
    KernelChoice choice_;
    bool has_tolerance_ = false, has_max_iterations_ = false, stochastic_ = false;
    CheckReport report_;
    std::vector<std::string> nan_failures_;
    int runs_ = 0;
    int completed_ = 0;            // solves of the kernel under check that returned
    int judged_convergence_ = 0;   // of them, the ones whose convergence was judged
    std::string first_throw_;      // what the first solve of the kernel that threw said
    double smallest_b_ = INFINITY;
    long worst_iterations_ = 0;
    std::string first_failure_[kCount];
    int more_failures_[kCount] = {};
};

}  // namespace

CheckReport checkSolver(const std::string& spec, const CheckOptions& options) {
    return SolverChecker(spec, options).run();
}

}  // namespace rad::conformance
