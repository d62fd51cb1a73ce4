// Kernel parameters declared as data. A kernel lists its ParamSpecs once; the command
// line (`NAME:key=value,...`), the scene file's `pipeline` block and the sandbox's widgets
// are all built from that one list, and every lookup is checked against it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace rad {

enum class ParamType { Integer, Real, Boolean, Word };

using ParamValue = std::variant<std::int64_t, double, bool, std::string>;

struct ParamSpec {
    std::string name;
    ParamType type = ParamType::Real;
    ParamValue default_value;
    double min = 0.0, max = 0.0;         // inclusive range for numbers (min > max: none)
    std::vector<std::string> choices;    // allowed words (empty: any word)
    std::string doc;                     // one line

    static ParamSpec integer(std::string name, std::int64_t def, std::int64_t lo, std::int64_t hi,
                             std::string doc);
    static ParamSpec real(std::string name, double def, double lo, double hi, std::string doc);
    static ParamSpec boolean(std::string name, bool def, std::string doc);
    static ParamSpec word(std::string name, std::string def, std::vector<std::string> choices,
                          std::string doc);
};

std::string toString(const ParamValue& value);
std::string typeName(ParamType type);
// "[1e-12, 1]", "{sweep, row}", "true|false": what a value may be.
std::string describeRange(const ParamSpec& spec);

// A kernel's parameter values, complete (defaults filled in) and validated.
class Params {
public:
    Params() = default;
    Params(std::vector<ParamSpec> specs, std::map<std::string, ParamValue> values)
        : specs_(std::move(specs)), values_(std::move(values)) {}

    std::int64_t integer(const std::string& name) const;
    double real(const std::string& name) const;  // integers convert
    bool boolean(const std::string& name) const;
    const std::string& word(const std::string& name) const;
    const ParamValue& value(const std::string& name) const;

    const std::vector<ParamSpec>& specs() const { return specs_; }
    const std::map<std::string, ParamValue>& values() const { return values_; }
    // Replace one value (checked against its spec; throws UserError).
    void set(const std::string& name, const std::string& text);

private:
    std::vector<ParamSpec> specs_;
    std::map<std::string, ParamValue> values_;
};

// "NAME" or "NAME:key=value,key=value", split but not yet checked.
struct KernelChoice {
    std::string name;
    std::vector<std::pair<std::string, std::string>> settings;
    std::string str() const;  // back to the NAME:key=value form
};
KernelChoice parseKernelChoice(const std::string& text);  // throws UserError on syntax

// Checks settings against specs and fills defaults; `context` prefixes error messages
// (e.g. "--solver" or "scene.json: pipeline.solver").
Params resolveParams(const std::vector<ParamSpec>& specs, const KernelChoice& choice,
                     const std::string& context);

}  // namespace rad
