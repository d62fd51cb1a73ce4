// The lesson format (sandbox/lessons/): its checks name the file and line, the expression
// language of measures and claims, and a tiny lesson run end to end.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "lessons/expression.h"
#include "lessons/json_lines.h"
#include "lessons/lesson.h"
#include "lessons/report.h"
#include "lessons/runner.h"

namespace fs = std::filesystem;
using namespace rad;
using namespace rad::lessons;

namespace {

// Writes DIR/NN_slug/lesson.json under the build folder and returns the folder.
fs::path writeLesson(const std::string& slug, const std::string& text) {
    const fs::path folder = fs::path(RAD_BINARY_DIR) / "test-lessons" / slug;
    fs::create_directories(folder);
    std::ofstream(folder / "lesson.json") << text;
    return folder;
}

const std::string kFurnace = std::string(RAD_SOURCE_DIR) + "/scenes/furnace_cube/furnace_cube.json";

// A complete small lesson: the furnace, 6 elements, exact form factors, Jacobi. `claim` is its check.
std::string furnaceLesson(const std::string& claim, const std::string& extra_step_key = "") {
    return R"J({
  "title": {"en": "Furnace", "cs": "Pec"},
  "steps": [
    {
      "narration": {"en": "Solve.", "cs": "Řeš."},
      "label": "jacobi",
      "pipeline": {"scene": ")J" + kFurnace + R"J(", "mesher": "none", "form_factors": "exact",
                   "solver": "jacobi:tolerance=1e-8"},)J" + extra_step_key + R"J(
      "actions": ["run"],
      "show": {"views": ["scene", "convergence"], "width": 64, "height": 64},
      "measure": {"B": "radiosity(floor)", "it": "iterations()", "n": "elements()"}
    }
  ],
  "claim": {"check": ")J" + claim + R"J(", "en": "B = 2.", "cs": "B = 2."}
}
)J";
}

std::string errorOf(const fs::path& folder) {
    try {
        loadLesson(folder);
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

double eval(const std::string& text, const std::map<std::string, Value>& names = {}) {
    const Expression e = Expression::parse(text, "test");
    return e.number([&](const std::string& n) { return names.at(n); },
                    [](const Node& c) -> Value { throw UserError("no function " + c.text); });
}

}  // namespace

TEST(LessonExpression, ArithmeticPrecedenceAndComparisons) {
    EXPECT_DOUBLE_EQ(eval("1 + 2 * 3"), 7.0);
    EXPECT_DOUBLE_EQ(eval("(1 + 2) * 3"), 9.0);
    EXPECT_DOUBLE_EQ(eval("-2 * -3"), 6.0);
    EXPECT_DOUBLE_EQ(eval("10 / 4 - 1"), 1.5);
    EXPECT_DOUBLE_EQ(eval("1e-3 * 2"), 0.002);
    EXPECT_DOUBLE_EQ(eval("abs(1 - 3)"), 2.0);
    EXPECT_DOUBLE_EQ(eval("2 < 3"), 1.0);
    EXPECT_DOUBLE_EQ(eval("3 <= 3 and 4 > 5"), 0.0);
    EXPECT_DOUBLE_EQ(eval("3 >= 4 or 1 < 2"), 1.0);
    EXPECT_DOUBLE_EQ(eval("not 0"), 1.0);
    EXPECT_DOUBLE_EQ(eval("1 + 1 < 3 and 2 * 2 == 4"), 1.0);  // comparisons bind looser than arithmetic
}

TEST(LessonExpression, WithinIsARangeCheck) {
    EXPECT_DOUBLE_EQ(eval("-0.45 within -0.5 +- 0.1"), 1.0);
    EXPECT_DOUBLE_EQ(eval("-0.65 within -0.5 +- 0.1"), 0.0);
    EXPECT_DOUBLE_EQ(eval("3.05 within 3 ± 0.1"), 1.0);  // the UTF-8 sign works too
    EXPECT_DOUBLE_EQ(eval("x within 2 * y +- 1", {{"x", Value::number(5)}, {"y", Value::number(2)}}), 1.0);
}

TEST(LessonExpression, NamesAndSeriesFunctions) {
    const std::map<std::string, Value> v{{"gs", Value::number(58)},
                                         {"jacobi", Value::number(112)},
                                         {"n", Value::of({100, 200, 400, 800})},
                                         {"t", Value::of({1, 4, 16, 64})}};
    EXPECT_DOUBLE_EQ(eval("gs < 0.7 * jacobi", v), 1.0);
    EXPECT_NEAR(eval("slope(n, t)", v), 2.0, 1e-12);  // t = N^2 / 10^4: log-log slope 2
    EXPECT_DOUBLE_EQ(eval("last(t) / first(t)", v), 64.0);
    EXPECT_DOUBLE_EQ(eval("at(n, 2) + count(n) + max(t) + min(n)", v), 400.0 + 4 + 64 + 100);
    EXPECT_DOUBLE_EQ(eval("mean(t)", v), 85.0 / 4.0);
    const std::map<std::string, Value> cross{{"x", Value::of({1, 10, 100})},
                                             {"cubic", Value::of({1e-3, 1, 1e3})},
                                             {"square", Value::of({1e-2, 1, 1e2})}};
    EXPECT_NEAR(eval("crossing(x, cubic, square)", cross), 10.0, 1e-9);  // 1e-3 x^3 = 1e-2 x^2 at x = 10
    // A series where a number is needed is an error, not a silent first value.
    EXPECT_THROW(eval("n < 3", v), UserError);
}

TEST(LessonExpression, SyntaxErrorsNameTheColumn) {
    try {
        Expression::parse("a < (b + ", "lesson.json:7: claim.check");
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("lesson.json:7: claim.check: column 10"), std::string::npos) << e.what();
    }
    EXPECT_THROW(Expression::parse("a within b", "w"), UserError);  // the range is missing
    EXPECT_THROW(Expression::parse("a $ b", "w"), UserError);
    EXPECT_THROW(Expression::parse("a b", "w"), UserError);
    EXPECT_THROW(Expression::parse("f(1,", "w"), UserError);
}

TEST(LessonExpression, NamesInSkipTheWordsOfRunFunctions) {
    const Expression e = Expression::parse("time(form_factors) / t_exact + slope(n, t)", "w");
    EXPECT_EQ(namesIn(*e.root()), (std::vector<std::string>{"t_exact", "n", "t"}));
    ASSERT_EQ(externalCallsIn(*e.root()).size(), 1u);
    EXPECT_EQ(externalCallsIn(*e.root())[0]->text, "time");
}

TEST(LessonJsonLines, KeysAndElementsHaveTheirLines) {
    const std::string text = "{\n  \"a\": 1,\n  \"steps\": [\n    {\"x\": 2},\n    {\n      \"y\": [3,\n 4]\n    }\n  ]\n}\n";
    const JsonLines lines(text);
    EXPECT_EQ(lines.line("/a"), 2);
    EXPECT_EQ(lines.line("/steps"), 3);
    EXPECT_EQ(lines.line("/steps/0"), 4);
    EXPECT_EQ(lines.line("/steps/0/x"), 4);
    EXPECT_EQ(lines.line("/steps/1"), 5);
    EXPECT_EQ(lines.line("/steps/1/y"), 6);
    EXPECT_EQ(lines.line("/steps/1/y/1"), 7);
    EXPECT_EQ(lines.line("/steps/1/y/9"), 6);  // no such element: its nearest parent
}

TEST(LessonFormat, UnknownKeyNamesFileAndLine) {
    const fs::path folder = writeLesson("90_unknown_key", furnaceLesson("B > 0", "\n      \"colour\": \"red\","));
    const std::string error = errorOf(folder);
    // The key is on line 9 of the file written above.
    EXPECT_NE(error.find((folder / "lesson.json").string() + ":9: steps[0]: unknown key \"colour\""), std::string::npos)
        << error;
    EXPECT_NE(error.find("valid keys: narration, label, pipeline"), std::string::npos) << error;
}

TEST(LessonFormat, MissingSceneNamesFileAndLine) {
    std::string text = furnaceLesson("B > 0");
    text.replace(text.find(kFurnace), kFurnace.size(), "no/such/scene.json");
    const fs::path folder = writeLesson("91_missing_scene", text);
    const std::string error = errorOf(folder);
    EXPECT_NE(error.find((folder / "lesson.json").string() + ":7: steps[0].pipeline.scene: no such scene file"), std::string::npos)
        << error;
}

TEST(LessonFormat, ClaimOverAnUnknownQuantityIsRefused) {
    const fs::path folder = writeLesson("92_unknown_quantity", furnaceLesson("abs(B_floor / 2 - 1) < 1e-6"));
    const std::string error = errorOf(folder);
    EXPECT_NE(error.find((folder / "lesson.json").string() + ":14: claim.check: unknown quantity 'B_floor'"), std::string::npos)
        << error;
    EXPECT_NE(error.find("measured before it: B, it, n"), std::string::npos) << error;
}

TEST(LessonFormat, BadMeasuresAndSpecsAreRefused) {
    auto refused = [](const std::string& slug, const std::string& from, const std::string& to, const std::string& what) {
        std::string text = furnaceLesson("B > 0");
        text.replace(text.find(from), from.size(), to);
        const std::string error = errorOf(writeLesson(slug, text));
        EXPECT_NE(error.find(what), std::string::npos) << slug << ": " << error;
    };
    refused("93_bad_stage", "\"iterations()\"", "\"time(meshing)\"", ":11: steps[0].measure.it: time(STAGE): unknown word 'meshing'");
    refused("94_bad_surface", "radiosity(floor)", "radiosity(roof)", "no surface 'roof'");
    refused("95_bad_function", "\"elements()\"", "\"element_count()\"", "unknown function 'element_count'");
    refused("96_bad_spec", "jacobi:tolerance=1e-8", "jacobi:tolerence=1e-8", ":8: steps[0].pipeline.solver");
    refused("97_bad_action", "[\"run\"]", "[\"solve\"]", ":9: steps[0].actions[0]: unknown action \"solve\"");
    refused("98_no_czech", "\"en\": \"Solve.\", \"cs\": \"Řeš.\"", "\"en\": \"Solve.\"", "needs \"cs\"");
    refused("87_bad_repeats", "\"label\": \"jacobi\",", "\"label\": \"jacobi\", \"repeats\": 0,",
            ":6: steps[0].repeats: must be an integer in [1, 20]");
}

// "repeats": K makes each run K times from a fresh pipeline, each measure the least of its K
// values: the furnace's B and iterations are the same every time, and the log shows K runs.
TEST(LessonRun, RepeatsMakeEachRunAgainAndKeepTheLeast) {
    std::string text = furnaceLesson("abs(B / 2 - 1) < 1e-6");
    text.replace(text.find("\"label\": \"jacobi\","), 18, "\"label\": \"jacobi\", \"repeats\": 3,");
    const Lesson lesson = loadLesson(writeLesson("86_repeats", text));
    ASSERT_EQ(lesson.steps.at(0).repeats, 3);
    std::vector<std::string> lines;
    RunnerOptions options;
    options.log = [&](const std::string& line) { lines.push_back(line); };
    LessonRunner runner(lesson, options);
    const Outcome& outcome = runner.runAll();
    EXPECT_TRUE(outcome.held) << outcome.explanation;
    ASSERT_EQ(lines.size(), 3u);
    EXPECT_NE(lines[2].find("repeat 3/3"), std::string::npos) << lines[2];
    const Lesson single = loadLesson(writeLesson("85_once", furnaceLesson("B > 0")));
    LessonRunner once(single, RunnerOptions{});  // (the runner keeps a reference to its lesson)
    EXPECT_EQ(outcome.values.at("it").numbers.at(0), once.runAll().values.at("it").numbers.at(0));
}

// A step's "display" and show.display name display kernels (core/display.h), checked against
// their registry with the file and line.
TEST(LessonFormat, BadDisplaysAreRefused) {
    const fs::path a = writeLesson("88_bad_display", furnaceLesson("B > 0", "\n      \"display\": \"final_gather:samples=0\","));
    std::string error = errorOf(a);
    EXPECT_NE(error.find((a / "lesson.json").string() + ":9: steps[0].display"), std::string::npos) << error;
    EXPECT_NE(error.find("samples"), std::string::npos) << error;
    std::string text = furnaceLesson("B > 0");
    const std::string from = "\"width\": 64";
    text.replace(text.find(from), from.size(), "\"display\": \"phong\", \"width\": 64");
    const fs::path b = writeLesson("87_bad_show_display", text);
    error = errorOf(b);
    EXPECT_NE(error.find("steps[0].show.display"), std::string::npos) << error;
    EXPECT_NE(error.find("phong"), std::string::npos) << error;
}

// error(probes) through the step's display: the `flat` kernel must give what the error measure's
// own flat reconstruction gives (error(probes_flat)); final gathering on the furnace, where
// B = B_e / (1 - rho) everywhere, is exact in expectation, so its probe error is Monte Carlo
// noise alone and falls with the samples (64 times the shadow rays: ideally 1/8 of the error).
TEST(LessonRun, ProbeErrorThroughTheStepsDisplay) {
    auto lessonWith = [](const std::string& display) {
        std::string text = furnaceLesson("e_display >= 0", "\n      \"display\": \"" + display + "\",");
        const std::string from = "\"n\": \"elements()\"";
        text.replace(text.find(from), from.size(),
                     from + ", \"e_display\": \"error(probes)\", \"e_flat\": \"error(probes_flat)\", "
                           "\"e_floor\": \"surface_error(floor)\"");
        return text;
    };
    const Lesson flat = loadLesson(writeLesson("86_display_flat", lessonWith("flat")));
    LessonRunner flat_runner(flat, RunnerOptions{});
    const Outcome& f = flat_runner.runAll();
    EXPECT_EQ(f.values.at("e_display").numbers.at(0), f.values.at("e_flat").numbers.at(0));
    // surface_error(floor): the analytic reference's B = B_e / (1 - rho) = 2, solved to 1e-8.
    EXPECT_LT(f.values.at("e_floor").numbers.at(0), 1e-6);
    auto gatherError = [&](const std::string& slug, const std::string& spec) {
        const Lesson lesson = loadLesson(writeLesson(slug, lessonWith(spec)));
        LessonRunner runner(lesson, RunnerOptions{});
        return runner.runAll().values.at("e_display").numbers.at(0);
    };
    const double few = gatherError("85_display_gather_few", "final_gather:samples=16,light_samples=4");
    const double many = gatherError("84_display_gather_many", "final_gather:samples=1024,light_samples=256");
    std::printf("final gather on the furnace: probe error %.4f (4 shadow rays), %.4f (256)\n", few, many);
    EXPECT_GT(few, 0.0);
    EXPECT_LT(many, 0.5 * few);
}

TEST(LessonRun, TinyLessonEndToEnd) {
    const fs::path folder = writeLesson("99_tiny", furnaceLesson("abs(B / 2 - 1) < 1e-6 and n == 6"));
    const Lesson lesson = loadLesson(folder);
    EXPECT_EQ(lesson.number, 99);
    EXPECT_EQ(lesson.title.in(Language::cs), "Pec");
    const fs::path out = fs::path(RAD_BINARY_DIR) / "test-lessons" / "99_tiny-out";
    fs::remove_all(out);
    RunnerOptions options;
    options.figures = out;
    LessonRunner runner(lesson, options);
    const Outcome& outcome = runner.runAll();
    EXPECT_TRUE(outcome.held) << outcome.explanation;
    EXPECT_NEAR(outcome.values.at("B").numbers.at(0), 2.0, 1e-6);  // B = B_e / (1 - rho) = 1 / 0.5
    EXPECT_GT(outcome.values.at("it").numbers.at(0), 10.0);
    ASSERT_EQ(outcome.steps.size(), 1u);
    ASSERT_EQ(outcome.steps[0].figures.size(), 2u);  // the scene and the convergence chart
    for (const Figure& f : outcome.steps[0].figures) EXPECT_GT(fs::file_size(out / f.file), 500u) << f.file;
    writeReport(out / "report.md", lesson, outcome, Language::cs, 0);
    std::ifstream report(out / "report.md");
    const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("Tvrzení platí."), std::string::npos) << text;
    EXPECT_NE(text.find("| `B` |"), std::string::npos) << text;
}

// RunnerOptions::cancel: a step that would run for many seconds (the hemicube's rows of a fine
// Cornell box) throws Cancelled within a second of cancel(), and a runner cancelled before it
// starts a step does not start it.
TEST(LessonRun, CancelStopsARunningStepWithinASecond) {
    const std::string cornell = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
    const Lesson lesson = loadLesson(writeLesson("88_cancel", R"J({
  "title": {"en": "Long", "cs": "Dlouhá"},
  "steps": [
    {
      "narration": {"en": "Solve.", "cs": "Řeš."},
      "pipeline": {"scene": ")J" + cornell + R"J(", "mesher": "uniform:max_edge=0.02",
                   "form_factors": "hemicube:resolution=256", "solver": "southwell:tolerance=1e-9"},
      "actions": ["run"],
      "measure": {"n": "elements()"}
    }
  ],
  "claim": {"check": "n > 0", "en": "Elements.", "cs": "Elementy."}
}
)J"));
    using Clock = std::chrono::steady_clock;
    CancelToken token;
    RunnerOptions options;
    options.cancel = token;
    LessonRunner runner(lesson, options);
    Clock::time_point cancelled_at{};
    std::thread canceller([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        cancelled_at = Clock::now();
        token.cancel();
    });
    const Clock::time_point start = Clock::now();
    bool threw = false;
    try {
        runner.runStep();
    } catch (const Cancelled&) {
        threw = true;
    }
    const Clock::time_point end = Clock::now();
    canceller.join();
    ASSERT_TRUE(threw) << "the step finished in " << std::chrono::duration<double>(end - start).count()
                       << " s, before the cancel: make it longer";
    const double reaction_s = std::chrono::duration<double>(end - cancelled_at).count();
    EXPECT_LT(reaction_s, 1.0) << "the runner took " << reaction_s << " s to stop after cancel()";

    CancelToken already;
    already.cancel();
    RunnerOptions cancelled_options;
    cancelled_options.cancel = already;
    LessonRunner idle(lesson, cancelled_options);
    EXPECT_THROW(idle.runStep(), Cancelled);
    EXPECT_EQ(idle.next(), 0u);  // the step was not started
}

TEST(LessonRun, FalseClaimDoesNotHold) {
    const Lesson lesson = loadLesson(writeLesson("89_false", furnaceLesson("B > 3")));
    LessonRunner runner(lesson, RunnerOptions{});
    EXPECT_FALSE(runner.runAll().held);
    EXPECT_NE(runner.outcome().explanation.find("(fails)"), std::string::npos) << runner.outcome().explanation;
}

TEST(LessonFiles, EveryShippedLessonLoads) {
    const auto folders = listLessons(fs::path(RAD_SOURCE_DIR) / "lessons");
    EXPECT_FALSE(folders.empty());
    for (const fs::path& folder : folders) EXPECT_NO_THROW(loadLesson(folder)) << folder;
}

// The measures of a hierarchical solve (solver_statistic, links, link_share) take literal
// arguments, checked with the file and line; colouring links needs a picked element.
TEST(LessonFormat, BadLinkMeasuresAreRefused) {
    auto refused = [](const std::string& slug, const std::string& from, const std::string& to, const std::string& what) {
        std::string text = furnaceLesson("B > 0");
        text.replace(text.find(from), from.size(), to);
        const std::string error = errorOf(writeLesson(slug, text));
        EXPECT_NE(error.find(what), std::string::npos) << slug << ": " << error;
    };
    refused("83_links_negative", "\"iterations()\"", "\"links(-1)\"", ":11: steps[0].measure.it: links(LEVEL): takes one level");
    refused("82_links_fraction", "\"iterations()\"", "\"links(1.5)\"", "links(LEVEL): takes one level");
    refused("81_link_share_order", "\"iterations()\"", "\"link_share(0.5, 0.1, 2)\"", "link_share(D_MIN, D_MAX, MAX_LEVEL): takes two distances");
    refused("80_statistic_number", "\"iterations()\"", "\"solver_statistic(3)\"", "solver_statistic(NAME): takes the name");
    refused("79_links_no_pick", "\"views\": [\"scene\", \"convergence\"]", "\"views\": [\"scene\"], \"colouring\": \"links\"",
            "colouring links shows the links of a picked element");
}

// On the furnace (rho = 0.5, B = 2 everywhere) solved hierarchically from its 6 faces: elements()
// counts the leaves (as the solver's own statistic does), the links by level add up to the links,
// every link lies in the shell [0, 100) at a level <= 100, the error is measured on the leaves,
// and the links figure is drawn. A gathering solver without statistics is told so at run time.
TEST(LessonRun, HierarchicalMeasuresOnTheFurnace) {
    std::string text = furnaceLesson(
        "n == leaves and links == l0 + l1 + l2 + l3 + l4 + l5 + l6 + l7 + l8 + l9 and all == 1 and e < 0.03");
    auto replace = [&](const std::string& from, const std::string& to) { text.replace(text.find(from), from.size(), to); };
    replace("jacobi:tolerance=1e-8", "hierarchical:epsilon=1e-3,min_area=1e-3,tolerance=1e-6");
    replace("[\"run\"]", "[\"run\", {\"pick\": 0}]");
    replace("\"views\": [\"scene\", \"convergence\"]", "\"views\": [\"scene\"], \"colouring\": \"links\"");
    std::string levels;
    for (int k = 0; k < 10; ++k) levels += ", \"l" + std::to_string(k) + "\": \"links(" + std::to_string(k) + ")\"";
    replace("\"n\": \"elements()\"", "\"n\": \"elements()\", \"leaves\": \"solver_statistic(leaves)\", \"links\": "
                                     "\"solver_statistic(links)\", \"all\": \"link_share(0, 100, 100)\", \"e\": "
                                     "\"surface_error(floor)\"" + levels);
    const Lesson lesson = loadLesson(writeLesson("78_hierarchical", text));
    const fs::path out = fs::path(RAD_BINARY_DIR) / "test-lessons" / "78_hierarchical-out";
    fs::remove_all(out);
    RunnerOptions options;
    options.figures = out;
    LessonRunner runner(lesson, options);
    const Outcome& outcome = runner.runAll();
    EXPECT_TRUE(outcome.held) << outcome.explanation;
    EXPECT_GT(outcome.values.at("n").numbers.at(0), 6.0);  // the faces were split into leaves
    EXPECT_GT(outcome.values.at("links").numbers.at(0), 30.0);  // at least the 6 x 5 root pairs' worth
    ASSERT_EQ(outcome.steps[0].figures.size(), 1u);
    EXPECT_GT(fs::file_size(out / outcome.steps[0].figures[0].file), 500u);

    std::string plain = furnaceLesson("s > 0");
    plain.replace(plain.find("\"n\": \"elements()\""), 17, "\"n\": \"elements()\", \"s\": \"solver_statistic(links)\"");
    const Lesson jacobi = loadLesson(writeLesson("77_no_statistic", plain));
    LessonRunner jacobi_runner(jacobi, RunnerOptions{});
    try {
        jacobi_runner.runAll();
        ADD_FAILURE() << "solver_statistic(links) of jacobi was not refused";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("jacobi has no statistic 'links'"), std::string::npos) << e.what();
    }
}
