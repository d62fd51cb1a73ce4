// What every stage receives besides its input: a cancel token, a progress callback, a
// warning sink, the seed and the thread count. Kernels hold no global state; two
// pipelines can run side by side, each with its own context.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/errors.h"

namespace rad {

class CancelToken {
public:
    void cancel() { flag_->store(true, std::memory_order_relaxed); }
    bool cancelled() const { return flag_->load(std::memory_order_relaxed); }
    void reset() { flag_->store(false, std::memory_order_relaxed); }

private:
    std::shared_ptr<std::atomic<bool>> flag_ = std::make_shared<std::atomic<bool>>(false);
};

class OcclusionAnalysis;  // core/occlusion.h
class SceneServices;      // core/services.h

struct RunContext {
    CancelToken cancel;
    // Called with the stage name ("mesh", "form factors", "solve") and the fraction done
    // in [0, 1]; may be called from worker threads.
    std::function<void(const std::string& stage, double fraction)> progress;
    std::function<void(const std::string& message)> warn;
    std::uint64_t seed = 1;
    int threads = 0;  // 0: all cores
    // --effects all: compute everything, skip nothing the scene analysis would allow
    // (core/effects.h). Kernels that skip provably unneeded work check it.
    bool full_computation = false;
    // The mesh's conservative occlusion analysis (its pair table, rows made as they are read),
    // handed by the driver to a form-factor kernel whose traits say OcclusionUse::Pairs, valid
    // while the mesh is; null: a kernel that needs it sets up its own.
    const OcclusionAnalysis* occlusion = nullptr;
    // The mesh's shared services (rays, occlusion) when the caller (the driver) has them, valid
    // during FormFactorKernel::prepare() and the solve; null: a kernel builds what it needs itself.
    SceneServices* services = nullptr;

    void throwIfCancelled() const {
        if (cancel.cancelled()) throw Cancelled();
    }
    void report(const std::string& stage, double fraction) const {
        if (progress) progress(stage, fraction);
    }
    void warning(const std::string& message) const {
        if (warn) warn(message);
    }
};

}  // namespace rad
