// Edits that update live (issue 11, point 5): Driver::editSurface and Driver::moveSurface on a
// converged or a running solve, against a cold solve of the edited scene. The comparisons use
// the driver's own bound: each solve is within |r| / (1 - rho_max) of the exact solution of its
// mesh (README), so two solves of the same system differ by at most the sum of the two.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "lessons/lesson.h"
#include "lessons/runner.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

using Clock = std::chrono::steady_clock;

const char* kMesher = "uniform:max_edge=0.1";
// Gathered rows only: with reciprocal_emitters (the default) the light's columns are chosen at
// prepare() from the elements that emit then, which an emission edit does not redo, so a cold
// solve of the edited scene (the floor glowing: no longer small lights) has other form factors.
const char* kFormFactors = "hemicube:resolution=64,reciprocal_emitters=false";
const double kTolerance = 1e-6;

Scene cornellScene(const char* name = "cornell_box") {
    return loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/" + name + "/" + name + ".json");
}

int surfaceOf(const Scene& scene, const std::string& name) {
    for (std::size_t s = 0; s < scene.surfaces.size(); ++s)
        if (scene.surfaces[s].name == name) return int(s);
    ADD_FAILURE() << "no surface " << name;
    return 0;
}

// The scene with the edit made in its file's terms (what a user would write), for the cold solve.
Scene edited(Scene scene, const std::string& surface, std::optional<Rgb> emission, std::optional<Rgb> reflectance,
             Vec3 offset = Vec3(0.0)) {
    const int s = surfaceOf(scene, surface);
    if (emission) scene.surfaces[std::size_t(s)].emitted_radiosity = *emission;
    if (reflectance) scene.surfaces[std::size_t(s)].reflectance = *reflectance;
    for (InputPolygon& p : scene.polygons)
        if (p.surface == s)
            for (Vec3& v : p.vertices) v += offset;
    return scene;
}

// sum_i A_i sum_c |a_ic - b_ic| / sum_i A_i sum_c E_ic (the residual's norm) on `mesh`.
double relativeDifference(const Mesh& mesh, const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
    double difference = 0.0, emitted = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Rgb d = glm::abs(a[i] - b[i]), e = mesh.elements[i].emission;
        difference += mesh.elements[i].area * (d.r + d.g + d.b);
        emitted += mesh.elements[i].area * (e.r + e.g + e.b);
    }
    return difference / emitted;
}

double boundOf(const Mesh& mesh, double residual_a, double residual_b) {
    double rho_max = 0.0;
    for (const Element& e : mesh.elements) rho_max = std::max({rho_max, e.reflectance.r, e.reflectance.g, e.reflectance.b});
    return (residual_a + residual_b) / (1.0 - rho_max);
}

struct Reconvergence {
    long iterations = 0;
    double seconds = 0.0;
};

// Advance to the tolerance; the iterations and the wall time it took (the edit's own time included).
Reconvergence reconverge(Driver& driver, Clock::time_point since) {
    const long before = driver.edits().empty() ? 0 : driver.edits().back().iteration;
    while (driver.advance(1 << 30)) {
    }
    EXPECT_TRUE(driver.summary().converged);
    return {driver.summary().iterations - before, std::chrono::duration<double>(Clock::now() - since).count()};
}

// A cold solve of `scene` on a new driver: its iterations, solve time and solution.
struct Cold {
    std::unique_ptr<Driver> driver;
    SolveSummary summary;
    double solve_s = 0.0;
};
Cold coldSolve(const Scene& scene, const std::string& mesher, const std::string& form_factors, const std::string& solver) {
    Cold cold;
    cold.driver = test::makeDriver(scene, mesher, form_factors, solver);
    cold.driver->formFactors();
    cold.summary = cold.driver->solve();
    cold.solve_s = cold.driver->times().solve_s + cold.driver->times().form_factors_s;
    return cold;
}

// The light's intensity or colour slider moved: B_e -> k B_e on the only emitting surface. B is
// linear in B_e, channel by channel, so the driver scales the solution (B, and a shooter's dB:
// Driver::editSurface, superposition) instead of shooting (k - 1) B_e again, which would cost
// as many shots as the cold solve down to a residual tol k / |k - 1| (1.3x fewer shots than a
// cold restart at tolerance 1e-6 for a 5% change, 2.1x at 1e-3). Scaled, it takes no shot, and
// the answer is the cold solve's of the edited scene within both tolerances (issue 11's target:
// an emission change reconverges at least 5x faster than a restart; here in iterations, the
// times printed: 27-237x for southwell, 6-12x for jacobi).
TEST(LiveEdits, EmissionChangeOfTheOnlyLightIsScaledWithoutAShot) {
    const Scene scene = cornellScene();
    const Rgb light = scene.surfaces[std::size_t(surfaceOf(scene, "light"))].emitted_radiosity;
    for (const std::string solver : {"southwell:tolerance=1e-3", "southwell:tolerance=1e-6", "jacobi:tolerance=1e-6"}) {
        for (const Rgb k : {Rgb(1.05), Rgb(1.2), Rgb(0.5), Rgb(1.3, 0.9, 0.4)}) {
            auto driver = test::makeDriver(scene, kMesher, kFormFactors, solver);
            ASSERT_TRUE(driver->solve().converged);
            const auto start = Clock::now();
            EXPECT_EQ(driver->editSurface(driver->surfaceIndex("light"), k * light, std::nullopt),
                      EditContinuation::Scaled);
            const Reconvergence incremental = reconverge(*driver, start);
            const std::vector<Rgb> answer = driver->latest()->radiosity;
            const double residual = driver->summary().residual;
            // The cold restart on the same driver (the rows of F kept: both times are solver time).
            const auto cold_start = Clock::now();
            driver->beginSolve();
            const Reconvergence cold = reconverge(*driver, cold_start);
            const Mesh& mesh = driver->mesh();
            const double difference = relativeDifference(mesh, answer, driver->latest()->radiosity);
            const double bound = boundOf(mesh, residual, driver->summary().residual);
            std::printf("%s, light x(%.2f, %.2f, %.2f): scaled, %ld shots %.5f s; cold restart %ld iterations %.4f s "
                        "(%.0fx the time); |B_scaled - B_cold| %.2e <= %.2e\n",
                        solver.c_str(), k.r, k.g, k.b, incremental.iterations, incremental.seconds, cold.iterations,
                        cold.seconds, cold.seconds / incremental.seconds, difference, bound);
            // A grey k keeps the relative residual sum_i A_i sum_c |r_ic| / sum_i A_i sum_c E_ic as it was:
            // no shot. A coloured k weighs the channels anew, and the norm may land just above the
            // tolerance: a few shots (measured: 48 of southwell's 1,588 at 1e-3, 1 of jacobi's 22).
            if (k.r == k.g && k.g == k.b) EXPECT_EQ(incremental.iterations, 0) << solver;
            EXPECT_LE(5 * incremental.iterations, cold.iterations) << solver;  // at least 5x fewer
            EXPECT_GT(cold.iterations, 5) << solver;
            EXPECT_LE(difference, bound) << solver;
            // And against a new driver on the edited scene (its own mesh and form factors).
            const Cold fresh = coldSolve(edited(scene, "light", k * light, std::nullopt), kMesher, kFormFactors, solver);
            EXPECT_LE(relativeDifference(mesh, answer, fresh.driver->latest()->radiosity),
                      boundOf(mesh, residual, fresh.summary.residual))
                << solver;
        }
    }
}

// With a second emitter (the floor made to glow) nothing scales: the difference E' - E is shot
// (shooting) or the gather starts again from the current B (gathering), and the answer is the
// cold solve's of the edited scene within both tolerances; a channel of the light that goes
// from 0 to light cannot be a scale either.
TEST(LiveEdits, EmissionChangeWithTwoEmittersIsShotAsTheDifference) {
    const Scene scene = cornellScene();
    for (const std::string solver : {"southwell:tolerance=1e-6", "gauss_seidel:tolerance=1e-6"}) {
        auto driver = test::makeDriver(scene, kMesher, kFormFactors, solver);
        ASSERT_TRUE(driver->solve().converged);
        const Rgb glow(0.6, 0.5, 0.4);
        const EditContinuation how = driver->editSurface(driver->surfaceIndex("floor"), glow, std::nullopt);
        EXPECT_EQ(how, solver.rfind("southwell", 0) == 0 ? EditContinuation::Incremental : EditContinuation::WarmStart);
        const Reconvergence incremental = reconverge(*driver, Clock::now());
        EXPECT_GT(incremental.iterations, 0) << solver;
        const Cold cold = coldSolve(edited(scene, "floor", glow, std::nullopt), kMesher, kFormFactors, solver);
        EXPECT_LE(relativeDifference(driver->mesh(), driver->latest()->radiosity, cold.driver->latest()->radiosity),
                  boundOf(driver->mesh(), driver->summary().residual, cold.summary.residual))
            << solver;
        // Now the light is not the only emitter: its change is shot too.
        EXPECT_NE(driver->editSurface(driver->surfaceIndex("light"), Rgb(20.0), std::nullopt), EditContinuation::Scaled);
    }
    Scene red = cornellScene();
    red.surfaces[std::size_t(surfaceOf(red, "light"))].emitted_radiosity = Rgb(10.0, 0.0, 0.0);
    auto driver = test::makeDriver(red, kMesher, kFormFactors, "southwell:tolerance=1e-6");
    ASSERT_TRUE(driver->solve().converged);
    EXPECT_EQ(driver->editSurface(driver->surfaceIndex("light"), Rgb(10.0, 5.0, 0.0), std::nullopt),
              EditContinuation::Incremental);  // green from 0: no k_g
}

TEST(LiveEdits, ReflectanceChangeEqualsAColdSolveOfTheEditedScene) {
    const Scene scene = cornellScene();
    const std::string solver = "southwell:tolerance=" + test::num(kTolerance);
    auto driver = test::makeDriver(scene, kMesher, kFormFactors, solver);
    ASSERT_TRUE(driver->solve().converged);
    const Rgb blue(0.1, 0.2, 0.7);  // the red wall painted blue
    const auto start = Clock::now();
    EXPECT_EQ(driver->editSurface(driver->surfaceIndex("red_wall"), std::nullopt, blue), EditContinuation::Incremental);
    bool negative = false;
    for (const Rgb& d : driver->latest()->unshot) negative = negative || d.r < 0.0;
    EXPECT_TRUE(negative) << "less red reflected: negative unshot red on the wall";
    const Reconvergence incremental = reconverge(*driver, start);
    const Cold cold = coldSolve(edited(scene, "red_wall", std::nullopt, blue), kMesher, kFormFactors, solver);
    const Mesh& mesh = driver->mesh();
    const double difference = relativeDifference(mesh, driver->latest()->radiosity, cold.driver->latest()->radiosity);
    const double bound = boundOf(mesh, driver->summary().residual, cold.summary.residual);
    std::printf("red wall painted blue: incremental %ld shots %.4f s, cold %ld shots; |B_inc - B_cold| %.2e <= %.2e\n",
                incremental.iterations, incremental.seconds, cold.summary.iterations, difference, bound);
    EXPECT_LE(difference, bound);
    EXPECT_LT(incremental.iterations, cold.summary.iterations);
}

// The empty box with the exact kernel (its own pipeline: F is reciprocal and nothing is
// occluded, so the moved light's column by reciprocity is the column a cold solve computes).
TEST(LiveEdits, MovedLightEqualsAColdSolveOfTheMovedScene) {
    const Scene scene = cornellScene("cornell_box_empty");
    const std::string mesher = "uniform:max_edge=0.1", form_factors = "exact",
                      solver = "southwell:tolerance=" + test::num(kTolerance);
    const Vec3 offset(0.12, 0.0, -0.08);  // along the ceiling, toward the red wall and the front
    auto driver = test::makeDriver(scene, mesher, form_factors, solver);
    ASSERT_TRUE(driver->solve().converged);
    std::size_t light_elements = 0;
    for (const Element& e : driver->mesh().elements) light_elements += e.surface == surfaceOf(scene, "light");
    const auto start = Clock::now();
    EXPECT_EQ(driver->moveSurface(driver->surfaceIndex("light"), offset), EditContinuation::Incremental);
    EXPECT_EQ(driver->edits().back().rows_recomputed, light_elements) << "only the light's rows are computed again";
    const Reconvergence incremental = reconverge(*driver, start);
    const Cold cold = coldSolve(edited(scene, "light", std::nullopt, std::nullopt, offset), mesher, form_factors, solver);
    const Mesh& mesh = driver->mesh();
    ASSERT_EQ(mesh.size(), cold.driver->mesh().size());
    for (std::size_t i = 0; i < mesh.size(); ++i)
        ASSERT_LT(glm::length(mesh.elements[i].centroid - cold.driver->mesh().elements[i].centroid), 1e-12);
    const double difference = relativeDifference(mesh, driver->latest()->radiosity, cold.driver->latest()->radiosity);
    const double bound = boundOf(mesh, driver->summary().residual, cold.summary.residual);
    std::printf("light moved: %zu rows recomputed, incremental %ld shots %.4f s, cold %ld shots %.4f s (rows "
                "included); |B_inc - B_cold| %.2e <= %.2e\n",
                light_elements, incremental.iterations, incremental.seconds, cold.summary.iterations, cold.solve_s,
                difference, bound);
    EXPECT_LE(difference, bound);
}

// The Cornell box with the hemicube: the other rows keep the visibility they had, and the
// hemicube is not exactly reciprocal, so the moved light's answer is close to, not within the
// tolerance of, a cold solve. Measured and bounded loosely.
TEST(LiveEdits, MovedLightWithTheHemicubeIsCloseToAColdSolve) {
    const Scene scene = cornellScene();
    const std::string solver = "southwell:tolerance=" + test::num(kTolerance);
    const Vec3 offset(0.08, 0.0, 0.05);
    auto driver = test::makeDriver(scene, kMesher, kFormFactors, solver);
    ASSERT_TRUE(driver->solve().converged);
    EXPECT_EQ(driver->moveSurface(driver->surfaceIndex("light"), offset), EditContinuation::Incremental);
    reconverge(*driver, Clock::now());
    const Cold cold = coldSolve(edited(scene, "light", std::nullopt, std::nullopt, offset), kMesher, kFormFactors, solver);
    const double difference =
        relativeDifference(driver->mesh(), driver->latest()->radiosity, cold.driver->latest()->radiosity);
    std::printf("light moved (hemicube): |B_inc - B_cold| / |E| = %.2e\n", difference);
    EXPECT_LT(difference, 0.02);
}

// Edits between advance() calls of a running solve, for each way a solver goes on.
TEST(LiveEdits, EditingDuringARunReachesTheEditedScenesSolution) {
    const Scene scene = cornellScene();
    const Rgb green(0.5, 0.6, 0.1);
    struct Case {
        std::string solver;
        EditContinuation how;
    };
    for (const Case& c : {Case{"southwell:tolerance=1e-6", EditContinuation::Incremental},
                          Case{"southwell:tolerance=1e-6,overshoot=0.3", EditContinuation::Incremental},
                          Case{"jacobi:tolerance=1e-6", EditContinuation::WarmStart},
                          Case{"gauss_seidel:tolerance=1e-6", EditContinuation::WarmStart},
                          Case{"direct", EditContinuation::Restarted}}) {
        auto driver = test::makeDriver(scene, kMesher, kFormFactors, c.solver);
        driver->beginSolve();
        driver->advance(c.how == EditContinuation::Incremental ? 40 : 1);
        EXPECT_EQ(driver->editSurface(driver->surfaceIndex("green_wall"), std::nullopt, green), c.how) << c.solver;
        reconverge(*driver, Clock::now());
        // Against the same solver's cold solve: a shooter spreads rows by reciprocity, a gatherer
        // reads them as they are, and the hemicube is not exactly reciprocal (they differ by ~5% here).
        const Cold cold = coldSolve(edited(scene, "green_wall", std::nullopt, green), kMesher, kFormFactors, c.solver);
        const double difference =
            relativeDifference(driver->mesh(), driver->latest()->radiosity, cold.driver->latest()->radiosity);
        const double bound = boundOf(driver->mesh(), driver->summary().residual, cold.summary.residual);
        EXPECT_LE(difference, std::max(bound, 1e-9)) << c.solver;
        std::printf("%s: edited mid-run (%s), |B - B_cold| %.2e <= %.2e\n", c.solver.c_str(),
                    continuationName(driver->edits().back().how), difference, bound);
    }
}

TEST(LiveEdits, StochasticSolversRestartAndBadEditsAreRefused) {
    const Scene scene = cornellScene();
    auto driver = test::makeDriver(scene, kMesher, kFormFactors, "stochastic_southwell:tolerance=1e-3");
    driver->beginSolve();
    driver->advance(5);
    EXPECT_EQ(driver->editSurface(driver->surfaceIndex("light"), Rgb(10.0), std::nullopt), EditContinuation::Restarted);
    EXPECT_EQ(driver->latest()->iteration, 0);
    for (const Rgb& d : driver->latest()->unshot) EXPECT_GE(std::min({d.r, d.g, d.b}), 0.0);
    EXPECT_THROW(driver->surfaceIndex("no_such_wall"), UserError);
    EXPECT_THROW(driver->editSurface(0, std::nullopt, Rgb(1.5, 0.5, 0.5)), UserError);
    EXPECT_THROW(driver->editSurface(0, Rgb(-1.0, 0.0, 0.0), std::nullopt), UserError);
    EXPECT_THROW(driver->editSurface(99, Rgb(1.0), std::nullopt), UserError);
    EXPECT_THROW(driver->moveSurface(0, Vec3(NAN, 0.0, 0.0)), UserError);
    try {
        driver->surfaceIndex("no_such_wall");
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("red_wall"), std::string::npos) << "the error lists the surfaces";
    }
}

// The lesson format's edit action: checked when the file is read (unknown keys, unknown
// surfaces, values out of range, with the file and line), and run: the furnace with a brighter
// floor goes on from the converged solve in fewer sweeps than the first solve took.
std::string lessonWithActions(const std::string& actions, const std::string& claim) {
    const std::string furnace = std::string(RAD_SOURCE_DIR) + "/scenes/furnace_cube/furnace_cube.json";
    return R"J({
  "title": {"en": "Edit", "cs": "Změna"},
  "steps": [
    {
      "narration": {"en": "Solve.", "cs": "Řeš."},
      "pipeline": {"scene": ")J" + furnace + R"J(", "mesher": "none", "form_factors": "exact",
                   "solver": "southwell:tolerance=1e-8"},
      "actions": ["run"],
      "measure": {"first": "iterations()"}
    },
    {
      "narration": {"en": "Edit.", "cs": "Změna."},
      "actions": )J" + actions + R"J(,
      "measure": {"again": "edit_iterations()", "seconds": "edit_time()"}
    }
  ],
  "claim": {"check": ")J" + claim + R"J(", "en": "Fewer.", "cs": "Méně."}
}
)J";
}

std::filesystem::path writeLesson(const std::string& slug, const std::string& text) {
    const std::filesystem::path folder = std::filesystem::path(RAD_BINARY_DIR) / "test-lessons" / slug;
    std::filesystem::create_directories(folder);
    std::ofstream(folder / "lesson.json") << text;
    return folder;
}

std::string lessonError(const std::filesystem::path& folder) {
    try {
        lessons::loadLesson(folder);
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

TEST(LiveEditsLesson, BadEditActionsAreRefusedWithFileAndLine) {
    const std::string unknown_key =
        lessonError(writeLesson("80_edit_unknown_key", lessonWithActions(R"([{"edit": {"surface": "floor", "colour": [1, 1, 1]}}, "run"])", "again > 0")));
    EXPECT_NE(unknown_key.find("lesson.json:"), std::string::npos) << unknown_key;
    EXPECT_NE(unknown_key.find("colour"), std::string::npos) << unknown_key;
    const std::string unknown_surface =
        lessonError(writeLesson("81_edit_unknown_surface", lessonWithActions(R"([{"edit": {"surface": "roof", "emission": [1, 1, 1]}}, "run"])", "again > 0")));
    EXPECT_NE(unknown_surface.find("no surface 'roof'"), std::string::npos) << unknown_surface;
    EXPECT_NE(unknown_surface.find("lesson.json:"), std::string::npos) << unknown_surface;
    const std::string out_of_range =
        lessonError(writeLesson("82_edit_range", lessonWithActions(R"([{"edit": {"surface": "floor", "reflectance": [1.5, 0, 0]}}, "run"])", "again > 0")));
    EXPECT_NE(out_of_range.find("out of range"), std::string::npos) << out_of_range;
    const std::string empty =
        lessonError(writeLesson("83_edit_empty", lessonWithActions(R"([{"edit": {"surface": "floor"}}, "run"])", "again > 0")));
    EXPECT_NE(empty.find("needs"), std::string::npos) << empty;
}

TEST(LiveEditsLesson, AnEditGoesOnFromTheConvergedSolve) {
    const lessons::Lesson lesson = lessons::loadLesson(writeLesson(
        "84_edit_runs", lessonWithActions(R"([{"edit": {"surface": "floor", "emission": [1.1, 1.1, 1.1]}}, "run"])",
                                          "again < first and seconds > 0")));
    lessons::LessonRunner runner(lesson, {});
    const lessons::Outcome& outcome = runner.runAll();
    EXPECT_TRUE(outcome.held) << outcome.explanation;
}

}  // namespace
}  // namespace rad
