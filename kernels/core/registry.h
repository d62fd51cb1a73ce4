// Kernels registered by name, one registry per stage. A kernel file ends with one line,
//
//     RAD_REGISTER_SOLVER(Southwell, "southwell", "progressive shooting ...", specs());
//
// and the kernel exists: `radiosity kernels` lists it, the command line and the scene
// files accept it, the sandbox shows it and the conformance tests run it. The kernels are
// compiled into an OBJECT library, so these registrations are never dropped by the linker.
#pragma once

#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "core/errors.h"
#include "core/params.h"

namespace rad {

// What a stage's kernels declare about themselves besides their parameters: the stage's
// `Interface::Traits` (e.g. SolverTraits: which form factors a solver needs, whether it
// shoots), read from the registry without constructing a kernel. Stages without traits get
// NoTraits; a kernel declares its own as `static constexpr Interface::Traits kTraits{...}`.
struct NoTraits {};

template <class Interface, class = void>
struct StageTraits {
    using type = NoTraits;
};
template <class Interface>
struct StageTraits<Interface, std::void_t<typename Interface::Traits>> {
    using type = typename Interface::Traits;
};

template <class Interface>
struct KernelEntry {
    std::string name;
    std::string summary;  // one line
    std::vector<ParamSpec> params;
    std::function<std::unique_ptr<Interface>(const Params&)> create;
    typename StageTraits<Interface>::type traits{};
};

// The kernel's kTraits when it declares them, else the stage's defaults.
template <class Interface, class Class, class = void>
struct DeclaredTraits {
    static constexpr typename StageTraits<Interface>::type value{};
};
template <class Interface, class Class>
struct DeclaredTraits<Interface, Class, std::void_t<decltype(Class::kTraits)>> {
    static constexpr typename StageTraits<Interface>::type value = Class::kTraits;
};

template <class Interface, class Class>
KernelEntry<Interface> makeKernelEntry(std::string name, std::string summary, std::vector<ParamSpec> params) {
    KernelEntry<Interface> entry;
    entry.name = std::move(name);
    entry.summary = std::move(summary);
    entry.params = std::move(params);
    entry.create = [](const Params& p) -> std::unique_ptr<Interface> { return std::make_unique<Class>(p); };
    entry.traits = DeclaredTraits<Interface, Class>::value;
    return entry;
}

// Stage traits: each interface says what its stage is called and which kernel is its
// reference (the one a student's kernel is compared with).
template <class Interface>
class Registry {
public:
    static Registry& instance() {
        static Registry registry;
        return registry;
    }

    // Registers a kernel; a name that is taken is refused (false) and remembered, so that the
    // programs can say so at start (registration runs before main, where nothing can be thrown).
    bool add(KernelEntry<Interface> entry) {
        const std::string name = entry.name;
        if (entries_.count(name)) {
            if (std::find(replaceable_.begin(), replaceable_.end(), name) != replaceable_.end()) {
                entries_[name] = std::move(entry);  // in place: pointers to the entry read the new kernel
                replaced_.push_back(name);
                return true;
            }
            refused_.push_back(name);
            return false;
        }
        entries_[name] = std::move(entry);
        return true;
    }
    // Names registered twice (the second registration was refused).
    const std::vector<std::string>& refusedDuplicates() const { return refused_; }
    // A plug-in reloaded (core/plugin.h, reloadPlugin) registers its own names again: while they
    // are replaceable, add() overwrites their entries in place and lists them in replaced().
    void setReplaceable(std::vector<std::string> names) {
        replaceable_ = std::move(names);
        replaced_.clear();
    }
    const std::vector<std::string>& replaced() const { return replaced_; }
    // Undoing a refused plug-in's registrations (core/plugin.cpp): its new entry goes (nothing
    // holds a pointer to it yet), and the names it was refused forget it.
    void remove(const std::string& name) { entries_.erase(name); }
    void forgetRefusedAfter(std::size_t count) {
        if (refused_.size() > count) refused_.resize(count);
    }

    const KernelEntry<Interface>* find(const std::string& name) const {
        auto it = entries_.find(name);
        return it == entries_.end() ? nullptr : &it->second;
    }

    // The entry, or a UserError naming the valid kernels.
    const KernelEntry<Interface>& get(const std::string& name, const std::string& context) const {
        if (const auto* entry = find(name)) return *entry;
        std::string valid;
        for (const auto& [n, e] : entries_) valid += (valid.empty() ? "" : ", ") + n;
        throw UserError(context + ": unknown " + std::string(Interface::kStage) + " kernel '" +
                        name + "'; valid kernels: " + valid);
    }

    std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const auto& [n, e] : entries_) out.push_back(n);
        return out;
    }
    const std::map<std::string, KernelEntry<Interface>>& entries() const { return entries_; }

private:
    std::map<std::string, KernelEntry<Interface>> entries_;
    std::vector<std::string> refused_;
    std::vector<std::string> replaceable_, replaced_;
};

template <class Interface>
Registry<Interface>& registry() {
    return Registry<Interface>::instance();
}

}  // namespace rad

#define RAD_REGISTER_KERNEL_(Interface, Class, Name, Summary, ...)                              \
    namespace {                                                                                   \
    [[maybe_unused]] const bool registered_kernel_ =                                              \
        ::rad::registry<Interface>().add(::rad::makeKernelEntry<Interface, Class>(Name, Summary, __VA_ARGS__)); \
    }
