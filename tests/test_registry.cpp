// The kernel registry and parameter parsing: every stage has its reference kernel,
// NAME:key=value specs are checked, and every error lists what is valid.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/driver.h"

namespace rad {
namespace {

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

TEST(Registry, EveryStageHasItsReferenceAndTheKernelsOfIssue2) {
    EXPECT_NE(registry<Mesher>().find(Mesher::kReference), nullptr);
    EXPECT_NE(registry<FormFactorKernel>().find(FormFactorKernel::kReference), nullptr);
    EXPECT_NE(registry<Solver>().find(Solver::kReference), nullptr);
    for (const char* name : {"none", "uniform"}) EXPECT_NE(registry<Mesher>().find(name), nullptr) << name;
    for (const char* name : {"direct", "jacobi", "gauss_seidel", "southwell"})
        EXPECT_NE(registry<Solver>().find(name), nullptr) << name;
}

TEST(Registry, RefusesANameRegisteredTwiceAndRemembersIt) {
    Registry<Solver> local;
    const auto& southwell = *registry<Solver>().find("southwell");
    EXPECT_TRUE(local.add(southwell));
    KernelEntry<Solver> impostor = *registry<Solver>().find("jacobi");
    impostor.name = "southwell";
    EXPECT_FALSE(local.add(impostor));
    EXPECT_EQ(local.find("southwell")->summary, southwell.summary);  // the first stays
    ASSERT_EQ(local.refusedDuplicates().size(), 1u);
    EXPECT_EQ(local.refusedDuplicates()[0], "southwell");
    // The project's own kernels have no duplicates.
    EXPECT_TRUE(registry<Mesher>().refusedDuplicates().empty());
    EXPECT_TRUE(registry<FormFactorKernel>().refusedDuplicates().empty());
    EXPECT_TRUE(registry<Solver>().refusedDuplicates().empty());
}

TEST(Registry, EveryParameterHasADocAndAValidDefault) {
    auto check = [](const auto& entries) {
        for (const auto& [name, entry] : entries) {
            EXPECT_FALSE(entry.summary.empty()) << name;
            for (const ParamSpec& p : entry.params) {
                EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
                // The default, written out and read back, passes the kernel's own checks.
                KernelChoice choice{name, {{p.name, toString(p.default_value)}}};
                EXPECT_NO_THROW(resolveParams(entry.params, choice, "test")) << name << "." << p.name;
            }
        }
    };
    check(registry<Mesher>().entries());
    check(registry<FormFactorKernel>().entries());
    check(registry<Solver>().entries());
}

TEST(Params, SpecsParseAndFillDefaults) {
    const auto choice = chooseKernel<Solver>("jacobi:tolerance=1e-3,step=row", "--solver");
    EXPECT_EQ(choice.entry->name, "jacobi");
    EXPECT_DOUBLE_EQ(choice.params.real("tolerance"), 1e-3);
    EXPECT_EQ(choice.params.word("step"), "row");
    EXPECT_EQ(choice.params.integer("max_iterations"), 100000);
    EXPECT_EQ(chooseKernel<Mesher>("uniform:max_edge=0.25", "x").spec(), "uniform:max_edge=0.25,elements=2000");
}

TEST(Params, SpecsPrintRealsThatReadBackExactly) {
    // 12 digits where they suffice, as many as a real needs otherwise: spec() -> parse -> same value.
    for (double edge : {0.05, 0.1, 1.0 / 3.0, 0.123456789012345678, 1e-9 * 3.3, 7.0}) {
        char text[64];
        std::snprintf(text, sizeof text, "uniform:max_edge=%.17g", edge);
        const std::string printed = chooseKernel<Mesher>(text, "x").spec();
        EXPECT_EQ(chooseKernel<Mesher>(printed, "x").params.real("max_edge"), edge) << printed;
    }
    EXPECT_EQ(chooseKernel<Mesher>("uniform:max_edge=0.05", "x").spec(), "uniform:max_edge=0.05,elements=2000");
}

TEST(Params, ErrorsListWhatIsValid) {
    const std::string unknown_kernel = errorOf([] { chooseKernel<Solver>("jacoby", "--solver"); });
    EXPECT_NE(unknown_kernel.find("--solver"), std::string::npos);
    EXPECT_NE(unknown_kernel.find("jacobi"), std::string::npos);
    EXPECT_NE(unknown_kernel.find("southwell"), std::string::npos);

    const std::string unknown_key = errorOf([] { chooseKernel<Solver>("jacobi:tol=1", "--solver"); });
    EXPECT_NE(unknown_key.find("tol"), std::string::npos);
    EXPECT_NE(unknown_key.find("valid keys: tolerance, max_iterations, step"), std::string::npos) << unknown_key;

    const std::string range = errorOf([] { chooseKernel<Solver>("jacobi:tolerance=2", "--solver"); });
    EXPECT_NE(range.find("out of range"), std::string::npos) << range;
    EXPECT_NE(range.find("[0, 1]"), std::string::npos) << range;

    const std::string word = errorOf([] { chooseKernel<Solver>("jacobi:step=diagonal", "--solver"); });
    EXPECT_NE(word.find("{sweep, row}"), std::string::npos) << word;

    EXPECT_NE(errorOf([] { chooseKernel<Solver>("jacobi:max_iterations=1.5", "x"); }).find("not an integer"),
              std::string::npos);
    EXPECT_NE(errorOf([] { chooseKernel<Mesher>("uniform:max_edge=nan", "x"); }).find("finite"), std::string::npos);
    EXPECT_NE(errorOf([] { chooseKernel<Mesher>("uniform:max_edge", "x"); }).find("key=value"), std::string::npos);
    EXPECT_NE(errorOf([] { chooseKernel<Mesher>("none:x=1", "x"); }).find("takes no parameters"), std::string::npos);
    EXPECT_NE(errorOf([] { chooseKernel<Mesher>("uniform:max_edge=0.1,max_edge=0.2", "x"); }).find("given twice"),
              std::string::npos);
}

}  // namespace
}  // namespace rad
