#include "core/params.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "core/errors.h"

namespace rad {

ParamSpec ParamSpec::integer(std::string name, std::int64_t def, std::int64_t lo, std::int64_t hi,
                             std::string doc) {
    return {std::move(name), ParamType::Integer, def, double(lo), double(hi), {}, std::move(doc)};
}
ParamSpec ParamSpec::real(std::string name, double def, double lo, double hi, std::string doc) {
    return {std::move(name), ParamType::Real, def, lo, hi, {}, std::move(doc)};
}
ParamSpec ParamSpec::boolean(std::string name, bool def, std::string doc) {
    return {std::move(name), ParamType::Boolean, def, 1.0, 0.0, {}, std::move(doc)};
}
ParamSpec ParamSpec::word(std::string name, std::string def, std::vector<std::string> choices,
                          std::string doc) {
    return {std::move(name), ParamType::Word, std::move(def), 1.0, 0.0, std::move(choices),
            std::move(doc)};
}

std::string toString(const ParamValue& value) {
    struct Printer {
        std::string operator()(std::int64_t v) const { return std::to_string(v); }
        std::string operator()(double v) const {
            // 12 significant digits, more only where needed to read back to v exactly.
            char text[64];
            for (int digits = 12; digits <= 17; ++digits) {
                std::snprintf(text, sizeof text, "%.*g", digits, v);
                if (std::strtod(text, nullptr) == v) break;
            }
            return text;
        }
        std::string operator()(bool v) const { return v ? "true" : "false"; }
        std::string operator()(const std::string& v) const { return v; }
    };
    return std::visit(Printer{}, value);
}

std::string typeName(ParamType type) {
    switch (type) {
        case ParamType::Integer: return "integer";
        case ParamType::Real: return "number";
        case ParamType::Boolean: return "boolean";
        case ParamType::Word: return "word";
    }
    return "?";
}

std::string describeRange(const ParamSpec& spec) {
    switch (spec.type) {
        case ParamType::Boolean: return "true|false";
        case ParamType::Word: {
            if (spec.choices.empty()) return "any word";
            std::string out = "{";
            for (std::size_t i = 0; i < spec.choices.size(); ++i)
                out += (i ? ", " : "") + spec.choices[i];
            return out + "}";
        }
        case ParamType::Integer: {
            // The bounds are stored as doubles: convert back without overflowing int64.
            auto bound = [](double v) {
                if (v >= 9.2233720368547758e18) return std::numeric_limits<std::int64_t>::max();
                if (v <= -9.2233720368547758e18) return std::numeric_limits<std::int64_t>::min();
                return std::int64_t(v);
            };
            return "[" + toString(bound(spec.min)) + ", " + toString(bound(spec.max)) + "]";
        }
        case ParamType::Real:
            return "[" + toString(spec.min) + ", " + toString(spec.max) + "]";
    }
    return "";
}

namespace {

const ParamSpec* findSpec(const std::vector<ParamSpec>& specs, const std::string& name) {
    for (const ParamSpec& s : specs)
        if (s.name == name) return &s;
    return nullptr;
}

std::string validKeys(const std::vector<ParamSpec>& specs) {
    if (specs.empty()) return "it takes no parameters";
    std::string out = "valid keys: ";
    for (std::size_t i = 0; i < specs.size(); ++i) out += (i ? ", " : "") + specs[i].name;
    return out;
}

ParamValue parseValue(const ParamSpec& spec, const std::string& text, const std::string& context) {
    auto fail = [&](const std::string& why) -> ParamValue {
        throw UserError(context + ": " + spec.name + "=" + text + ": " + why + " (expected " +
                        typeName(spec.type) + " in " + describeRange(spec) + ")");
    };
    switch (spec.type) {
        case ParamType::Boolean:
            if (text == "true" || text == "1" || text == "yes" || text == "on") return true;
            if (text == "false" || text == "0" || text == "no" || text == "off") return false;
            return fail("not a boolean");
        case ParamType::Word:
            if (spec.choices.empty()) return text;
            for (const std::string& c : spec.choices)
                if (c == text) return text;
            return fail("not one of the choices");
        case ParamType::Integer: {
            std::size_t used = 0;
            long long v = 0;
            try { v = std::stoll(text, &used); } catch (...) { return fail("not an integer"); }
            if (used != text.size()) return fail("not an integer");
            if (double(v) < spec.min || double(v) > spec.max) return fail("out of range");
            return std::int64_t(v);
        }
        case ParamType::Real: {
            std::size_t used = 0;
            double v = 0;
            try { v = std::stod(text, &used); } catch (...) { return fail("not a number"); }
            if (used != text.size() || !std::isfinite(v)) return fail("not a finite number");
            if (v < spec.min || v > spec.max) return fail("out of range");
            return v;
        }
    }
    return fail("unknown type");
}

}  // namespace

const ParamValue& Params::value(const std::string& name) const {
    auto it = values_.find(name);
    if (it == values_.end())
        throw std::logic_error("kernel asked for undeclared parameter '" + name + "'");
    return it->second;
}
std::int64_t Params::integer(const std::string& name) const { return std::get<std::int64_t>(value(name)); }
double Params::real(const std::string& name) const {
    const ParamValue& v = value(name);
    if (auto* i = std::get_if<std::int64_t>(&v)) return double(*i);
    return std::get<double>(v);
}
bool Params::boolean(const std::string& name) const { return std::get<bool>(value(name)); }
const std::string& Params::word(const std::string& name) const { return std::get<std::string>(value(name)); }

void Params::set(const std::string& name, const std::string& text) {
    const ParamSpec* spec = findSpec(specs_, name);
    if (!spec) throw UserError("unknown parameter '" + name + "'; " + validKeys(specs_));
    values_[name] = parseValue(*spec, text, "parameter");
}

std::string KernelChoice::str() const {
    std::string out = name;
    for (std::size_t i = 0; i < settings.size(); ++i)
        out += (i ? "," : ":") + settings[i].first + "=" + settings[i].second;
    return out;
}

KernelChoice parseKernelChoice(const std::string& text) {
    // Control characters (a newline pasted into a spec) would break the one-line messages.
    for (unsigned char c : text) {
        if (c < 0x20 || c == 0x7f) {
            std::string shown;
            for (unsigned char d : text) {
                char hex[8];
                std::snprintf(hex, sizeof hex, "\\x%02x", d);
                shown += d < 0x20 || d == 0x7f ? std::string(hex) : std::string(1, char(d));
            }
            throw UserError("'" + shown + "': a kernel spec cannot contain control characters");
        }
    }
    KernelChoice choice;
    const std::size_t colon = text.find(':');
    choice.name = text.substr(0, colon);
    if (choice.name.empty()) throw UserError("'" + text + "': missing kernel name (NAME or NAME:key=value,...)");
    if (colon == std::string::npos) return choice;
    // key=value items between commas; an empty one (",,", a trailing comma, nothing after
    // the colon) is an error like any other malformed item.
    const std::string rest = text.substr(colon + 1);
    for (std::size_t begin = 0;;) {
        const std::size_t comma = std::min(rest.find(',', begin), rest.size());
        const std::string item = rest.substr(begin, comma - begin);
        const std::size_t eq = item.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
            throw UserError("'" + text + "': '" + item + "' is not key=value");
        choice.settings.emplace_back(item.substr(0, eq), item.substr(eq + 1));
        if (comma == rest.size()) break;
        begin = comma + 1;
    }
    return choice;
}

Params resolveParams(const std::vector<ParamSpec>& specs, const KernelChoice& choice,
                     const std::string& context) {
    std::map<std::string, ParamValue> values;
    for (const ParamSpec& s : specs) values[s.name] = s.default_value;
    std::vector<std::string> seen;
    for (const auto& [key, text] : choice.settings) {
        if (std::find(seen.begin(), seen.end(), key) != seen.end())
            throw UserError(context + ": kernel '" + choice.name + "': parameter '" + key + "' is given twice");
        seen.push_back(key);
        const ParamSpec* spec = findSpec(specs, key);
        if (!spec)
            throw UserError(context + ": kernel '" + choice.name + "' has no parameter '" + key +
                            "'; " + validKeys(specs));
        values[key] = parseValue(*spec, text, context + ": " + choice.name);
    }
    return Params(specs, std::move(values));
}

}  // namespace rad
