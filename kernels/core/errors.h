// The two kinds of failure the tools report. A UserError is something the user must fix
// (bad input, usage, memory guard): exit 2, one line naming the file and line. A
// NumericalError is a failure of the computation (non-finite values, divergence): exit 3.
#pragma once

#include <stdexcept>
#include <string>

namespace rad {

struct UserError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct NumericalError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The run was cancelled through its cancel token.
struct Cancelled : std::runtime_error {
    Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace rad
