// flat: the radiosity seen at a point is the value of the element that holds it,
//     B(x) = B_i  for x in element i,
// the solution exactly as the finite-element method computed it (piecewise constant basis,
// lecture section 3). Every element edge shows as a step: the reason for the other displays.
// No parameters.
#include "core/display.h"

namespace rad {

class FlatDisplay final : public Display {
public:
    explicit FlatDisplay(const Params&) {}

    void prepare(const Mesh&, const std::vector<Rgb>& radiosity, const RunContext&) override { radiosity_ = &radiosity; }

    Rgb radiosityAt(long element, const Vec3&, std::uint64_t) const override {
        return (*radiosity_)[std::size_t(element)];  // B(x) = B_i
    }

private:
    const std::vector<Rgb>* radiosity_ = nullptr;
};

}  // namespace rad

RAD_REGISTER_DISPLAY(rad::FlatDisplay, "flat", "the value of the element holding the point (piecewise constant)", {})
