// libFuzzer target: the kernel-spec parser, rad::chooseKernel for every stage. A
// UserError (one line) is the expected failure. An accepted spec must print, through
// StageChoice::spec(), a text that parses again to the same kernel and parameters
// (reals exactly: spec() prints as many digits as they need); and the kernel must be constructible from it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <variant>

#include "core/driver.h"
#include "core/errors.h"

namespace {

[[noreturn]] void bug(const std::string& why) {
    std::fprintf(stderr, "fuzz invariant violated: %s\n", why.c_str());
    std::abort();
}

bool sameValue(const rad::ParamValue& a, const rad::ParamValue& b) {
    if (a.index() != b.index()) return false;
    if (const double* x = std::get_if<double>(&a)) {
        const double y = std::get<double>(b);
        return *x == y || (std::isnan(*x) && std::isnan(y));
    }
    return a == b;
}

template <class Interface>
void check(const std::string& text) {
    rad::StageChoice<Interface> choice;
    try {
        choice = rad::chooseKernel<Interface>(text, "fuzz");
    } catch (const rad::UserError& e) {
        // Every refusal is one line, whatever the input holds (control characters are
        // refused and shown escaped; tests/test_bad_inputs.cpp FuzzSpecNewlineInKernelName).
        if (std::string(e.what()).find_first_of("\r\n") != std::string::npos)
            bug(std::string("error message is not one line: ") + e.what());
        return;
    }
    if (!choice.entry) bug("accepted without a kernel: " + text);
    const std::string printed = choice.spec();
    rad::StageChoice<Interface> again;
    try {
        again = rad::chooseKernel<Interface>(printed, "fuzz (re-read)");
    } catch (const rad::UserError& e) {
        bug("'" + text + "' is accepted but its spec() '" + printed + "' is not: " + e.what());
    }
    if (again.entry != choice.entry) bug("spec() names another kernel: " + printed);
    for (const auto& [key, value] : choice.params.values())
        if (!sameValue(value, again.params.value(key)))
            bug("spec() changes " + key + ": '" + text + "' -> '" + printed + "'");
    // Construction may reject a combination of parameters, but only with a UserError.
    try {
        choice.entry->create(choice.params);  // a unique_ptr, destroyed at once
    } catch (const rad::UserError&) {
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    check<rad::Mesher>(text);
    check<rad::FormFactorKernel>(text);
    check<rad::Solver>(text);
    return 0;
}
