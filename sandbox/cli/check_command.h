// `radiosity check [--plugin FILE.so] STAGE:NAME[:key=value,...]`: the conformance properties of
// one kernel (kernels/conformance/; STAGE: solver, mesher, form-factors), each printed as PASS or FAIL with its numbers and one
// sentence on what it means and what usually breaks it. Exit status: 0 every property passed,
// 1 one failed, 2 bad input (an unknown stage or kernel, a bad setting).
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct CheckCommandOptions {
    std::string kernel;  // STAGE:NAME[:key=value,...]
    std::uint64_t seed = 1;
    bool quiet = false;
};

void addCheckOptions(CLI::App& command, CheckCommandOptions& options);
int runCheckCommand(const CheckCommandOptions& options);

}  // namespace rad::cli
