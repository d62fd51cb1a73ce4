// The conformance check of `radiosity check` (kernels/conformance/) over every registered
// solver: the same properties, the same bar, for a kernel in the tree and a student's plug-in.
// Every property must pass (or be skipped with its reason, e.g. the residual of a stochastic
// solver); a failure prints the whole report, as a student would see it.
#include <gtest/gtest.h>

#include <chrono>

#include "conformance/solver_checks.h"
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

class ConformanceEverySolver : public ::testing::TestWithParam<std::string> {};

TEST_P(ConformanceEverySolver, PassesEveryProperty) {
    const auto start = std::chrono::steady_clock::now();
    const conformance::CheckReport report = conformance::checkSolver(GetParam());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_TRUE(report.passed()) << conformance::formatReport(report);
    // Every property was judged, or says why it was not.
    ASSERT_EQ(report.properties.size(), 8u);
    for (const auto& p : report.properties) {
        EXPECT_FALSE(p.numbers.empty()) << p.name;
        EXPECT_FALSE(p.meaning.empty()) << p.name;
    }
    std::printf("%s: %s(%.2f s)\n", GetParam().c_str(), report.passed() ? "passed " : "FAILED ", seconds);
}

std::string name(const ::testing::TestParamInfo<std::string>& info) {
    std::string out;
    for (char c : info.param) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return out;
}

INSTANTIATE_TEST_SUITE_P(Registered, ConformanceEverySolver, ::testing::ValuesIn(everySolver()), name);

TEST(Conformance, BadSpecsAreUserErrors) {
    EXPECT_THROW(conformance::checkSolver("no_such_solver"), UserError);
    EXPECT_THROW(conformance::checkSolver("jacobi:tol=1"), UserError);
}

}  // namespace
}  // namespace rad
