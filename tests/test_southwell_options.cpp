// Progressive refinement's own improvements (issue 11, point 4), each against plain Southwell
// on the Cornell box:
//   overshoot = w (Feda & Purgathofer 1992; Gortler et al. 1993): the same B within the
//     tolerance's bound, in fewer shots, and dB stays exactly the residual of S = B - dB;
//   ambient = true (Cohen, Chen, Wallace & Greenberg 1988): B and the residual are those of
//     plain Southwell to the bit, and the display B + rho B_amb is closer to the converged
//     solution early on (area-weighted mean), meeting B at convergence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

const char* kMesher = "uniform:max_edge=0.1";
const char* kFormFactors = "hemicube:resolution=64";

std::unique_ptr<Driver> cornell(const std::string& solver) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    return test::makeDriver(scene, kMesher, kFormFactors, solver);
}

// sum_i A_i sum_c |a_ic - b_ic| / sum_i A_i sum_c E_ic: the norm the residual is reported in.
double relativeDifference(const Mesh& mesh, const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
    double difference = 0.0, emitted = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Rgb d = glm::abs(a[i] - b[i]), e = mesh.elements[i].emission;
        difference += mesh.elements[i].area * (d.r + d.g + d.b);
        emitted += mesh.elements[i].area * (e.r + e.g + e.b);
    }
    return difference / emitted;
}

// Area-weighted mean over every element, the three channels summed.
double areaMean(const Mesh& mesh, const std::vector<Rgb>& values) {
    double sum = 0.0, area = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        sum += mesh.elements[i].area * (values[i].r + values[i].g + values[i].b);
        area += mesh.elements[i].area;
    }
    return sum / area;
}

double largestReflectance(const Mesh& mesh) {
    double most = 0.0;
    for (const Element& e : mesh.elements) most = std::max({most, e.reflectance.r, e.reflectance.g, e.reflectance.b});
    return most;
}

TEST(SouthwellOvershoot, ConvergesToPlainSouthwellInFewerShots) {
    const double tolerance = 1e-6;
    auto driver = cornell("southwell:tolerance=" + test::num(tolerance));
    const SolveSummary plain = driver->solve();
    ASSERT_TRUE(plain.converged);
    const std::vector<Rgb> reference = driver->latest()->radiosity;
    const Mesh& mesh = driver->mesh();
    // |B - B*| <= |r| / (1 - rho_max) for each solve (README), so two solves differ by at most the sum.
    const double rho_max = largestReflectance(mesh);
    std::printf("plain southwell: %ld shots to %.1e (%zu elements)\n", plain.iterations, tolerance, mesh.size());
    long best = plain.iterations;
    for (const double w : {0.1, 0.2, 0.3, 0.5}) {
        driver->setSolver(chooseKernel<Solver>("southwell:tolerance=" + test::num(tolerance) +
                                                   ",overshoot=" + test::num(w), "test"));  // same mesh and rows
        const SolveSummary over = driver->solve();
        ASSERT_TRUE(over.converged) << "overshoot " << w;
        const double bound = (plain.residual + over.residual) / (1.0 - rho_max);
        const double difference = relativeDifference(mesh, driver->latest()->radiosity, reference);
        std::printf("overshoot %.1f: %ld shots (%.2fx plain), |B - B_plain| %.2e <= bound %.2e\n", w, over.iterations,
                    double(over.iterations) / double(plain.iterations), difference, bound);
        EXPECT_LE(difference, bound) << "overshoot " << w;
        best = std::min(best, over.iterations);
        // Measured: 0.1 and 0.2 take fewer shots, 0.3 about as many, 0.5 more (the overshot light comes back).
        if (w <= 0.2) EXPECT_LT(over.iterations, plain.iterations) << "overshoot " << w << " took no fewer shots";
    }
    EXPECT_LT(best, plain.iterations);
}

// dB is the residual of the shot solution S = B - dB, for the operator Southwell shoots with
// (row k of F spread by reciprocity: rho_j F_kj A_k / A_j), computed here from every row.
TEST(SouthwellOvershoot, UnshotRadiosityStaysTheExactResidual) {
    auto driver = cornell("southwell:overshoot=0.5,tolerance=0");
    driver->beginSolve();
    driver->advance(60);
    const auto snapshot = driver->latest();
    const Mesh& mesh = driver->mesh();
    const std::size_t n = mesh.size();
    bool negative = false;
    std::vector<Rgb> shot(n), gathered(n, Rgb(0.0));
    for (std::size_t k = 0; k < n; ++k) {
        shot[k] = snapshot->radiosity[k] - snapshot->unshot[k];  // S = B - dB
        negative = negative || snapshot->unshot[k].r < 0.0;
    }
    EXPECT_TRUE(negative) << "an overshoot leaves the shooter a negative dB";
    FormFactorMatrix& f = driver->formFactors();
    for (std::size_t k = 0; k < n; ++k) {
        if (shot[k] == Rgb(0.0)) continue;
        const std::span<const double> row = f.row(k);
        for (std::size_t j = 0; j < n; ++j) gathered[j] += row[j] * mesh.elements[k].area / mesh.elements[j].area * shot[k];
    }
    double worst = 0.0, scale = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
        const Element& e = mesh.elements[j];
        const Rgb residual = e.emission + e.reflectance * gathered[j] - shot[j];  // E + rho F S - S
        const Rgb d = glm::abs(residual - snapshot->unshot[j]);
        worst = std::max({worst, d.r, d.g, d.b});
        scale = std::max({scale, std::abs(snapshot->radiosity[j].r), std::abs(snapshot->radiosity[j].g)});
    }
    EXPECT_LE(worst, 1e-9 * scale);
}

TEST(SouthwellAmbient, LeavesTheSolutionAloneAndShowsMoreOfItEarly) {
    auto plain = cornell("southwell:tolerance=1e-6");
    auto ambient = cornell("southwell:tolerance=1e-6,ambient=true");
    const SolveSummary converged = plain->solve();
    const std::vector<Rgb> solution = plain->latest()->radiosity;
    const Mesh& mesh = plain->mesh();
    const double target = areaMean(mesh, solution);
    plain->beginSolve();
    ambient->beginSolve();
    EXPECT_TRUE(plain->latest()->display_radiosity.empty()) << "no display term without ambient";
    long done = 0;
    for (const long shots : {1L, 10L, 50L, 200L}) {
        plain->advance(shots - done);
        ambient->advance(shots - done);
        done = shots;
        const auto a = ambient->latest(), p = plain->latest();
        ASSERT_EQ(a->iteration, shots);
        // B and the residual: bit for bit those of plain Southwell.
        EXPECT_EQ(a->radiosity, p->radiosity) << "at shot " << shots;
        EXPECT_EQ(a->unshot, p->unshot) << "at shot " << shots;
        EXPECT_EQ(a->residual, p->residual) << "at shot " << shots;
        ASSERT_EQ(a->display_radiosity.size(), mesh.size());
        const double shown = areaMean(mesh, a->display_radiosity), bare = areaMean(mesh, a->radiosity);
        std::printf("shot %ld: area-mean B %.4f, displayed %.4f, converged %.4f\n", shots, bare, shown, target);
        EXPECT_LT(std::abs(shown - target), std::abs(bare - target)) << "at shot " << shots;
    }
    // At convergence the ambient term is below the tolerance's share: the display is B.
    ambient->advance(1 << 30);
    ASSERT_TRUE(ambient->summary().converged);
    EXPECT_EQ(ambient->summary().iterations, converged.iterations);
    EXPECT_LE(relativeDifference(mesh, ambient->latest()->display_radiosity, ambient->latest()->radiosity),
              10.0 * converged.tolerance);
}

}  // namespace
}  // namespace rad
