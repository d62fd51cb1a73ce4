// The conformance check of `radiosity check` (kernels/conformance/) over every registered
// solver: the same properties, the same bar, for a kernel in the tree and a student's plug-in.
// Every property must pass (or be skipped with its reason, e.g. the residual of a stochastic
// solver); a failure prints the whole report, as a student would see it.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <functional>

#include "conformance/display_checks.h"
#include "conformance/form_factor_checks.h"
#include "conformance/mesher_checks.h"
#include "conformance/solver_checks.h"
#include "core/display.h"
#include "core/plugin.h"
#include "core/stages.h"

namespace rad {
namespace {

// Every registered solver, and its row-stepping variant where it has one.
std::vector<std::string> everySolver() {
    std::vector<std::string> specs;
    for (const auto& [name, entry] : registry<Solver>().entries()) {
        specs.push_back(name);
        for (const ParamSpec& p : entry.params)
            if (p.name == "step") specs.push_back(name + ":step=row");
    }
    return specs;
}

// Every registered form-factor kernel, and each other choice of its `strategy` (montecarlo's
// point pairs besides its default hemisphere rays): a strategy is another estimator, with its
// own errors.
std::vector<std::string> everyFormFactorKernel() {
    std::vector<std::string> specs;
    for (const auto& [name, entry] : registry<FormFactorKernel>().entries()) {
        specs.push_back(name);
        for (const ParamSpec& p : entry.params)
            if (p.name == "strategy")
                for (const std::string& choice : p.choices)
                    if (choice != toString(p.default_value)) specs.push_back(name + ":strategy=" + choice);
    }
    return specs;
}

// Known failures the check found in kernels of the tree, each with what is wrong: the test
// requires them to fail still (so that a fix is noticed and its line removed) and every other
// property to pass.
struct KnownFailure {
    const char* stage;
    const char* kernel;
    const char* property;
    const char* why;
};
// None at present (discontinuity's undeclared T-vertices are anchored since issue 12).
constexpr std::array<KnownFailure, 0> kKnownFailures{};

void expectConformance(const conformance::CheckReport& report, std::size_t properties) {
    const std::string name = parseKernelChoice(report.spec).name;
    ASSERT_EQ(report.properties.size(), properties);
    for (const auto& p : report.properties) {
        EXPECT_FALSE(p.numbers.empty()) << p.name;  // every property judged, or says why it was not
        EXPECT_FALSE(p.meaning.empty()) << p.name;
        const KnownFailure* known = nullptr;
        for (const KnownFailure& k : kKnownFailures)
            if (report.stage == k.stage && name == k.kernel && p.name == k.property) known = &k;
        if (known)
            EXPECT_EQ(p.outcome, conformance::Outcome::Fail)
                << report.stage << ":" << name << " now passes '" << p.name << "': remove it from kKnownFailures";
        else  // passed, or does not apply: never failed, not run, or inconclusive
            EXPECT_TRUE(p.outcome == conformance::Outcome::Pass || p.outcome == conformance::Outcome::Skip)
                << p.name << "\n" << conformance::formatReport(report);
    }
}

class ConformanceEverySolver : public ::testing::TestWithParam<std::string> {};

TEST_P(ConformanceEverySolver, PassesEveryProperty) {
    const auto start = std::chrono::steady_clock::now();
    const conformance::CheckReport report = conformance::checkSolver(GetParam());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    expectConformance(report, 8);
    std::printf("%s: %s(%.2f s)\n", GetParam().c_str(), report.passed() ? "passed " : "failed ", seconds);
}

std::string name(const ::testing::TestParamInfo<std::string>& info) {
    std::string out;
    for (char c : info.param) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return out;
}

INSTANTIATE_TEST_SUITE_P(Registered, ConformanceEverySolver, ::testing::ValuesIn(everySolver()), name);

class ConformanceEveryMesher : public ::testing::TestWithParam<std::string> {};

TEST_P(ConformanceEveryMesher, PassesEveryProperty) { expectConformance(conformance::checkMesher(GetParam()), 7); }

INSTANTIATE_TEST_SUITE_P(Registered, ConformanceEveryMesher, ::testing::ValuesIn(registry<Mesher>().names()), name);

class ConformanceEveryFormFactorKernel : public ::testing::TestWithParam<std::string> {};

TEST_P(ConformanceEveryFormFactorKernel, PassesEveryProperty) {
    expectConformance(conformance::checkFormFactors(GetParam()), 8);
}

INSTANTIATE_TEST_SUITE_P(Registered, ConformanceEveryFormFactorKernel,
                         ::testing::ValuesIn(everyFormFactorKernel()), name);

class ConformanceEveryDisplay : public ::testing::TestWithParam<std::string> {};

TEST_P(ConformanceEveryDisplay, PassesEveryProperty) {
    const conformance::CheckReport report = conformance::checkDisplay(GetParam());
    expectConformance(report, 5);
    // flat and gouraud reconstruct from the element values: judged within range, never skipped as random.
    if (GetParam() == "flat" || GetParam() == "gouraud") {
        EXPECT_EQ(report.find("within range")->outcome, conformance::Outcome::Pass) << conformance::formatReport(report);
    }
}

INSTANTIATE_TEST_SUITE_P(Registered, ConformanceEveryDisplay, ::testing::ValuesIn(registry<Display>().names()), name);

// A property not run or inconclusive is counted apart in the summary, and the kernel does not pass.
TEST(Conformance, NotRunAndInconclusiveAreCountedApartAndDoNotPass) {
    conformance::CheckReport report;
    report.stage = "solver";
    report.spec = "x";
    for (const char* name : {"a", "b", "c", "d", "e"}) report.properties.push_back({name, conformance::Outcome::Pass, "", "m"});
    report.note(0, "1 <= 2");
    report.skip(1, "does not apply");
    EXPECT_TRUE(report.passed());
    report.inconclusive(2, "2 vs 6.67, allowed +- 8.25");
    EXPECT_FALSE(report.passed());
    report.notRunUnjudged("not judged: the solve threw");  // d and e: nothing was recorded for them
    report.fail(4, "3 > 2");                               // a failure outranks not run
    EXPECT_EQ(report.properties[3].outcome, conformance::Outcome::NotRun);
    EXPECT_EQ(report.properties[4].outcome, conformance::Outcome::Fail);
    const std::string text = conformance::formatReport(report);
    EXPECT_NE(text.find("INCONCLUSIVE  c: inconclusive: the residual is too large to tell: 2 vs 6.67"), std::string::npos) << text;
    EXPECT_NE(text.find("NOT RUN  d: not judged: the solve threw"), std::string::npos) << text;
    EXPECT_NE(text.find("solver:x: 1 passed, 1 failed, 1 inconclusive, 1 not run, 1 skipped"), std::string::npos) << text;
}

TEST(Conformance, BadSpecsAreUserErrors) {
    EXPECT_THROW(conformance::checkSolver("no_such_solver"), UserError);
    EXPECT_THROW(conformance::checkSolver("jacobi:tol=1"), UserError);
    EXPECT_THROW(conformance::checkMesher("no_such_mesher"), UserError);
    EXPECT_THROW(conformance::checkFormFactors("no_such_kernel"), UserError);
    EXPECT_THROW(conformance::checkDisplay("phong"), UserError);
    EXPECT_THROW(conformance::checkDisplay("final_gather:samples=0"), UserError);
}

// Loading refuses, with one line naming the file, what is not a plug-in (the end-to-end test,
// tests/plugins/end_to_end.sh, builds real ones: starters, another ABI, a duplicate name).
std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

TEST(Plugins, RefusesAMissingFileAndALibraryThatIsNoPlugin) {
    EXPECT_NE(errorOf([] { loadPlugin("/no/such/plugin.so"); }).find("/no/such/plugin.so: no such plug-in file"),
              std::string::npos);
    const char* libm = "/usr/lib/x86_64-linux-gnu/libm.so.6";
    if (!std::filesystem::exists(libm)) GTEST_SKIP() << libm << " is not here";
    const std::string error = errorOf([&] { loadPlugin(libm); });
    EXPECT_NE(error.find(std::string(libm) + ": not a radiosity plug-in"), std::string::npos) << error;
    EXPECT_NE(error.find("version " + std::to_string(kPluginAbi)), std::string::npos) << error;
    EXPECT_EQ(error.find('\n'), std::string::npos) << "one line";
    EXPECT_TRUE(loadedPlugins().empty());
}

// A refused plug-in leaves every registry as it was, though dlopen ran its registrations: the
// fixtures of tests/plugins/fixtures/, built in the tree (plugins.cmake). wrong_abi registers
// `wrong_abi_solver` and says it is of another interface version; duplicate registers `jacobi`.
TEST(Plugins, ARefusedPluginLeavesTheRegistriesAsTheyWere) {
    const std::vector<std::string> names = registry<Solver>().names();
    const std::size_t refused = registry<Solver>().refusedDuplicates().size();
    const std::string jacobi = registry<Solver>().get("jacobi", "test").summary;
    const std::string folder = RAD_PLUGIN_FIXTURES_DIR;

    const std::string error = errorOf([&] { loadPlugin(folder + "/wrong_abi.so"); });
    EXPECT_NE(error.find("built for plug-in interface version " + std::to_string(kPluginAbi + 1) +
                         ", this radiosity has version " + std::to_string(kPluginAbi)),
              std::string::npos)
        << error;
    EXPECT_EQ(registry<Solver>().find("wrong_abi_solver"), nullptr);
    EXPECT_EQ(registry<Solver>().names(), names);

    const std::string duplicate = errorOf([&] { loadPlugin(folder + "/duplicate.so"); });
    EXPECT_NE(duplicate.find("registers the solver 'jacobi' kernel, a name that exists"), std::string::npos) << duplicate;
    EXPECT_EQ(registry<Solver>().names(), names);
    EXPECT_EQ(registry<Solver>().get("jacobi", "test").summary, jacobi);  // the program's, not the plug-in's
    EXPECT_EQ(registry<Solver>().refusedDuplicates().size(), refused);
    EXPECT_EQ(pluginOf("solver", "wrong_abi_solver"), nullptr);
    EXPECT_TRUE(loadedPlugins().empty());
}

TEST(Plugins, ArgumentsLoseTheirPluginOptionsAndKeepTheRest) {
    unsetenv(kPluginEnvironment);
    std::string words[] = {"radiosity", "solve", "scene.json", "--solver", "jacobi"};
    char* argv[] = {words[0].data(), words[1].data(), words[2].data(), words[3].data(), words[4].data(), nullptr};
    EXPECT_EQ(loadPluginsFromArguments(5, argv), 5);
    EXPECT_EQ(std::string(argv[4]), "jacobi");
    std::string more[] = {"radiosity", "check", "--plugin=/no/such.so", "solver:x"};
    char* argv2[] = {more[0].data(), more[1].data(), more[2].data(), more[3].data(), nullptr};
    EXPECT_NE(errorOf([&] { loadPluginsFromArguments(4, argv2); }).find("/no/such.so: no such plug-in file"), std::string::npos);
    std::string last[] = {"radiosity", "kernels", "--plugin"};
    char* argv3[] = {last[0].data(), last[1].data(), last[2].data(), nullptr};
    EXPECT_NE(errorOf([&] { loadPluginsFromArguments(3, argv3); }).find("--plugin: needs a file"), std::string::npos);
}

}  // namespace
}  // namespace rad
