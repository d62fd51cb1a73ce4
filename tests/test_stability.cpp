// The stability suite (issue 5): every registered form-factor kernel and every registered
// solver on every hard scene of scenes/hard/. Asserts: every F_ij of a row in [0, 1] and
// finite, row sums at most 1 + the method's error, reciprocity of surface totals within
// it, the scene's exact values ("expected" block) within it, every B finite and
// non-negative, and near rho = 1 the honest bound: the method's row-sum error divided by
// 1 - rho. Form factors are computed once per (scene, kernel) and shared by the solvers.
#include <gtest/gtest.h>

#include "accuracy/reference.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

// What each kernel promises, as its doc block states it.
struct MethodError {
    std::string spec;
    double ff_relative;  // on a surface-to-surface form factor
    double ff_absolute;
    double row_sum;      // |sum_j F_ij - 1| in a closed scene; overshoot bound elsewhere
    double radiosity_relative;
};

std::vector<MethodError> formFactorKernels() {
    std::vector<MethodError> out;
    for (const auto& [name, entry] : registry<FormFactorKernel>().entries()) {
        if (name == "exact") out.push_back({"exact", 1e-6, 1e-12, 1e-6, 1e-6});
        // The hemicube converges to the point-to-area value at the centroid (+19.8% for
        // opposed unit squares), and misses or overcounts up to a pixel per element.
        else if (name == "hemicube") out.push_back({"hemicube:resolution=256", 0.25, 2e-3, 2e-3, 0.25});
        // Exact where nothing can block a pair, the hemicube's error where something may.
        else if (name == "auto") out.push_back({"auto:resolution=256", 0.25, 2e-3, 2e-3, 0.25});
        // Hit-or-miss with N rays: standard error sqrt(F (1 - F) / N) <= 0.5 / sqrt(N).
        else if (name == "montecarlo") {
            out.push_back({"montecarlo:strategy=hemisphere,samples=4096", 0.15, 4 * 0.5 / 64, 4 * 0.5 / 64, 0.2});
        } else out.push_back({name, 1.0, 1.0, 1e-3, 1.0});  // a student's kernel: sanity only
    }
    return out;
}

std::vector<std::string> hardScenes() {
    std::vector<std::string> out;
    for (const auto& entry : std::filesystem::directory_iterator(std::string(RAD_SOURCE_DIR) + "/scenes/hard"))
        if (entry.path().extension() == ".json" && !isReferenceFile(entry.path()))
            out.push_back(entry.path().stem().string());
    std::sort(out.begin(), out.end());
    return out;
}

// A stochastic solver's budget here: rays enough to be quick, iterations capped so that the
// scenes near rho = 1 stay fast (their bias bound then grows, honestly, with the unshot power).
std::string stochasticSettings(const std::string& solver) {
    if (solver == "stochastic_jacobi") return "rays=20000,burn_in=1e-3,tolerance=0,max_iterations=120";
    if (solver == "stochastic_southwell") return "rays=256,tolerance=1e-3,max_iterations=8000";
    return "rays=20000,tolerance=1e-4,max_iterations=200";
}

struct Case {
    std::string scene;
    MethodError method;
};

void PrintTo(const Case& c, std::ostream* out) { *out << c.scene << " with " << c.method.spec; }

class HardScenes : public ::testing::TestWithParam<Case> {};

TEST_P(HardScenes, StayStableAndMatchWhatIsKnown) {
    const Case& c = GetParam();
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/hard/" + c.scene + ".json");
    const std::string mesher = scene.pipeline.mesher.value_or("none");
    DriverOptions options;
    options.snapshot_every = 1 << 20;  // the suite needs only the final state
    auto driver = test::makeDriver(scene, mesher, c.method.spec, "direct", options);
    const Mesh& mesh = driver->mesh();
    FormFactorMatrix& F = driver->formFactors();
    F.computeAll();
    const std::size_t n = mesh.size();

    // Rows: finite, in [0, 1], sums at most 1 + the method's error.
    double worst_row_deficit = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        double sum = 0.0;
        for (std::size_t j = 0; j < n; ++j) {
            const double f = F.at(i, j);
            ASSERT_TRUE(std::isfinite(f) && f >= 0.0 && f <= 1.0) << "F(" << i << "," << j << ") = " << f;
            sum += f;
        }
        ASSERT_LE(sum, 1.0 + c.method.row_sum) << "row " << i;
        worst_row_deficit = std::max(worst_row_deficit, 1.0 - sum);
    }

    // Surface totals: F_{S->T} = sum_{i in S} A_i sum_{j in T} F_ij / A_S, and reciprocity
    // A_S F_{S->T} = A_T F_{T->S}.
    const std::size_t surfaces = mesh.surfaces.size();
    std::vector<double> area(surfaces, 0.0);
    std::vector<std::vector<double>> exchange(surfaces, std::vector<double>(surfaces, 0.0));  // A_S F_{S->T}
    for (std::size_t i = 0; i < n; ++i) {
        const int s = mesh.elements[i].surface;
        area[std::size_t(s)] += mesh.elements[i].area;
        for (std::size_t j = 0; j < n; ++j)
            exchange[std::size_t(s)][std::size_t(mesh.elements[j].surface)] += mesh.elements[i].area * F.at(i, j);
    }
    for (std::size_t s = 0; s < surfaces; ++s)
        for (std::size_t t = 0; t < s; ++t) {
            const double a = exchange[s][t], b = exchange[t][s];
            // Each side errs by up to ff_absolute on F, i.e. by ff_absolute A on A F.
            const double scale = area[s] + area[t];
            EXPECT_NEAR(a, b, c.method.ff_relative * std::max(a, b) + c.method.ff_absolute * scale)
                << mesh.surfaces[s].name << " <-> " << mesh.surfaces[t].name;
        }
    auto surfaceIndex = [&](const std::string& name) {
        for (std::size_t s = 0; s < surfaces; ++s)
            if (mesh.surfaces[s].name == name) return s;
        ADD_FAILURE() << "no surface " << name;
        return std::size_t(0);
    };
    for (const auto& expected : scene.expected.form_factors) {
        const std::size_t s = surfaceIndex(expected.from), t = surfaceIndex(expected.to);
        const double got = exchange[s][t] / area[s];
        EXPECT_NEAR(got, expected.value, c.method.ff_relative * expected.value + c.method.ff_absolute)
            << "F " << expected.from << " -> " << expected.to;
    }

    double rho_max = 0.0, emission_max = 0.0;
    bool uniform_rho = true;
    for (const Element& e : mesh.elements) {
        rho_max = std::max({rho_max, e.reflectance.r, e.reflectance.g, e.reflectance.b});
        emission_max = std::max({emission_max, e.emission.r, e.emission.g, e.emission.b});
        uniform_rho &= e.reflectance == mesh.elements[0].reflectance && e.reflectance.r == e.reflectance.g &&
                       e.reflectance.g == e.reflectance.b;
    }
    const bool closed = worst_row_deficit <= c.method.row_sum;

    for (const std::string& solver : registry<Solver>().names()) {
        std::string spec = solver;
        const auto choice = chooseKernel<Solver>(solver, "test");
        // Stochastic solvers use no F, so the form-factor kernel cannot change their result:
        // they run once per scene (with `exact`), on a budget of rays, and are held to their
        // own standard errors below instead of a tolerance.
        const bool stochastic = choice.entry->traits.error_model == ErrorModel::Stochastic;
        if (stochastic && c.method.spec != "exact") continue;
        // Neither does a method with form factors of its own (FormFactorAccess::None, e.g.
        // hierarchical): once per scene, checked on its own elements below.
        const bool own_form_factors = !stochastic && choice.entry->traits.form_factors == FormFactorAccess::None;
        if (own_form_factors && c.method.spec != "exact") continue;
        // A tolerance whose error bound |r| / (1 - rho) stays below the expected accuracy.
        const double tolerance = std::max(1e-14, 0.1 * scene.expected.relative_tolerance * (1.0 - rho_max));
        if (stochastic) spec += ":" + stochasticSettings(solver);
        else if (choice.params.values().count("tolerance"))
            spec += ":tolerance=" + test::num(tolerance) + ",max_iterations=5000000";
        driver->setSolver(chooseKernel<Solver>(spec, "test"));
        SolveSummary summary;
        if (own_form_factors && rho_max * 1.01 >= 1.0) {
            // Its own form factors' error delta (about 1%) makes its operator's spectral radius about
            // rho (1 + delta): at rho this near 1 it may diverge, which must be reported as such
            // (a NumericalError naming the divergence), never a NaN or a crash.
            try {
                summary = driver->solve();
            } catch (const NumericalError& e) {
                EXPECT_NE(std::string(e.what()).find("diverged"), std::string::npos) << spec << ": " << e.what();
                continue;
            }
        } else {
            summary = driver->solve();
        }
        if (!stochastic)
            EXPECT_TRUE(summary.converged) << spec << ": did not converge after " << summary.iterations
                                           << " iterations, residual " << summary.residual;
        // A stochastic solver's bias: the power left unshot (relative r: its residual, or
        // stochastic_jacobi's burn_in if larger) moves B by at most r sum A E / (1 - rho_max) in
        // the area-weighted L1 norm, so a surface's mean by at most that over A_S.
        const auto& standard_error = driver->latest()->standard_error;
        double stochastic_r = 0.0, emitted_power = 0.0;
        if (stochastic) {
            // None when the driver solved it without the solver (nothing reflects: B = E exactly).
            ASSERT_TRUE(standard_error.size() == n || (standard_error.empty() && summary.iterations == 0))
                << spec << ": no standard error";
            const Params& params = driver->solver().params;
            stochastic_r = std::max(params.values().count("burn_in") ? params.real("burn_in") : 0.0, summary.residual);
            for (const Element& e : mesh.elements) emitted_power += e.area * (e.emission.r + e.emission.g + e.emission.b);
        }
        auto stochasticAllowance = [&](std::size_t s, int ch) {
            double variance = 0.0;  // of the surface mean: sum A_i^2 SE_i^2 / A_S^2
            for (std::size_t i = 0; i < standard_error.size(); ++i)
                if (std::size_t(mesh.elements[i].surface) == s)
                    variance += std::pow(mesh.elements[i].area * standard_error[i][ch] / area[s], 2);
            const double bias = 1.01 * stochastic_r * emitted_power / ((1.0 - rho_max) * area[s]);
            return 5.0 * std::sqrt(variance) + bias;
        };
        const auto& B = driver->latest()->radiosity;
        if (own_form_factors) {
            // Stable on its own elements. The scenes' exact values hold for their own pipeline mesh
            // (REFERENCE.md), not for a method's own elements; what holds for any discretisation is
            // the energy balance of a closed room with one reflectance, within what 1% off in the
            // method's own row sums does: rho delta / (1 - rho (1 + delta)) (vacuous near rho = 1).
            const Mesh& own = *driver->latest()->mesh;
            ASSERT_EQ(B.size(), own.size()) << spec;
            double power = 0, emitted = 0;
            for (std::size_t i = 0; i < own.size(); ++i) {
                for (int ch = 0; ch < 3; ++ch)
                    ASSERT_TRUE(std::isfinite(B[i][ch]) && B[i][ch] >= -1e-12 * std::max(emission_max, 1.0))
                        << spec << " B[" << i << "] = " << B[i][ch];
                power += own.elements[i].area * B[i].r;
                emitted += own.elements[i].area * own.elements[i].emission.r;
            }
            const double delta = 0.01;
            const double relative = rho_max * (1.0 + delta) < 1.0 ? rho_max * delta / (1.0 - rho_max * (1.0 + delta)) : INFINITY;
            if (closed && uniform_rho && rho_max > 0)
                EXPECT_NEAR(power, emitted / (1.0 - rho_max), (1e-6 + relative) * emitted / (1.0 - rho_max)) << spec << ": energy balance";
            continue;
        }
        for (std::size_t i = 0; i < n; ++i)
            for (int ch = 0; ch < 3; ++ch)
                ASSERT_TRUE(std::isfinite(B[i][ch]) && B[i][ch] >= -1e-12 * std::max(emission_max, 1.0))
                    << spec << " B[" << i << "] = " << B[i][ch];

        // Exact values, within the method's error and the honest bound near rho = 1:
        // a row-sum error delta moves B by up to rho delta B / (1 - rho).
        std::vector<Rgb> mean(surfaces, Rgb(0.0));
        for (std::size_t i = 0; i < n; ++i)
            mean[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area * B[i] / area[std::size_t(mesh.elements[i].surface)];
        const bool shoots = driver->solver().entry->traits.shoots;
        for (const auto& expected : scene.expected.radiosity) {
            const std::size_t s = surfaceIndex(expected.surface);
            const Rgb& got = mean[s];
            if (shoots && c.method.spec != "exact") {
                // A shooting solver reaches S only through the shooters' rows, F_{T->S}
                // = A_S F_{S->T} / A_T. Where every such value is below the kernel's
                // resolution (a 1e-8 element seen by a hemicube pixel or 4096 rays), the
                // kernel cannot resolve S from outside: its documented aliasing.
                double seen = 0.0;
                for (std::size_t t = 0; t < surfaces; ++t)
                    if (t != s) seen = std::max(seen, exchange[s][t] / area[t]);
                if (seen < c.method.ff_absolute) continue;
            }
            if (stochastic) {
                // Rays reach S from T with probability F_{T->S}; where every one is below 3 over
                // the rays of a step, S gets (almost) no hits: its estimate is 0 with a standard
                // error of 0 (no per-ray contribution to estimate one from), unresolved as above.
                double seen = 0.0;
                for (std::size_t t = 0; t < surfaces; ++t)
                    if (t != s) seen = std::max(seen, exchange[s][t] / area[t]);
                if (seen * double(driver->solver().params.integer("rays")) < 3.0) continue;
            }
            for (int ch = 0; ch < 3; ++ch) {
                const double value = expected.value[ch];
                const double row_sum_bound = rho_max * worst_row_deficit * value / (1.0 - rho_max);
                const double method = c.method.spec == "exact" ? scene.expected.relative_tolerance
                                                                : c.method.radiosity_relative;
                double allowed = method * std::abs(value) + row_sum_bound + 1e-12 * emission_max;
                if (stochastic) allowed = scene.expected.relative_tolerance * std::abs(value) + stochasticAllowance(s, ch);
                EXPECT_NEAR(got[ch], value, allowed) << spec << " surface " << expected.surface;
            }
        }
        // Closed scene, uniform rho: sum A B = sum A E / (1 - rho).
        if (closed && uniform_rho && rho_max > 0) {
            double power = 0, emitted = 0;
            for (std::size_t i = 0; i < n; ++i) {
                power += mesh.elements[i].area * B[i].r;
                emitted += mesh.elements[i].area * mesh.elements[i].emission.r;
            }
            const double expected_power = emitted / (1.0 - rho_max);
            double allowed = (1e-6 + rho_max * c.method.row_sum / (1.0 - rho_max)) * expected_power;
            if (stochastic) {
                double variance = 0.0;  // of sum A B (red): sum A_i^2 SE_i^2
                for (std::size_t i = 0; i < standard_error.size(); ++i)
                    variance += std::pow(mesh.elements[i].area * standard_error[i].r, 2);
                allowed = 1e-6 * expected_power + 5.0 * std::sqrt(variance) +
                          1.01 * stochastic_r * emitted_power / (1.0 - rho_max);
            }
            EXPECT_NEAR(power, expected_power, allowed) << spec << ": energy balance";
        }
    }
}

std::vector<Case> allCases() {
    std::vector<Case> out;
    for (const std::string& scene : hardScenes())
        for (const MethodError& m : formFactorKernels()) out.push_back({scene, m});
    return out;
}

std::string caseName(const ::testing::TestParamInfo<Case>& info) {
    std::string out = info.param.scene + "_" + info.param.method.spec;
    for (char& ch : out)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    return out;
}

INSTANTIATE_TEST_SUITE_P(EveryKernel, HardScenes, ::testing::ValuesIn(allCases()), caseName);

}  // namespace
}  // namespace rad
