// Form factors whose every row throws (a student's assertion that fails): nothing can be
// judged, so no property may pass.
#include <span>
#include <stdexcept>

#include "core/plugin.h"
#include "core/stages.h"

RAD_PLUGIN()

namespace {

using namespace rad;

class ThrowingRows final : public FormFactorKernel {
public:
    explicit ThrowingRows(const Params&) {}
    void prepare(const Mesh&, const RunContext&) override {}
    void computeRow(std::size_t i, std::span<double>, const RunContext&) const override {
        throw std::logic_error("row " + std::to_string(i) + ": not written yet");
    }
    bool accountsForOcclusion() const override { return false; }
};

}  // namespace

RAD_REGISTER_FORM_FACTORS(ThrowingRows, "throwing_rows", "wrong: every row throws", std::vector<rad::ParamSpec>{})
