// Rows of F on demand, kept once computed; all rows in parallel with TBB.
#include <chrono>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/stages.h"

namespace rad {

FormFactorMatrix::FormFactorMatrix(std::shared_ptr<const FormFactorKernel> kernel,
                                   const Mesh& mesh, RunContext context)
    : kernel_(std::move(kernel)), mesh_(mesh), context_(std::move(context)),
      rows_(mesh.size()), once_(new std::once_flag[mesh.size()]), ready_(new std::atomic<bool>[mesh.size()]) {
    for (std::size_t i = 0; i < mesh.size(); ++i) ready_[i].store(false);
}

void FormFactorMatrix::computeRowInto(std::size_t i) {
    const std::size_t n = rows_.size();
    AlignedVector<double> row(paddedLength(n), 0.0);  // zeroed, padding included
    kernel_->computeRow(i, std::span<double>(row.data(), n), context_);
    for (std::size_t j = 0; j < n; ++j) {
        if (!std::isfinite(row[j]))
            throw NumericalError("form factor F(" + std::to_string(i) + "," + std::to_string(j) +
                                 ") is not finite");
    }
    rows_[i] = std::move(row);
    ready_[i].store(true, std::memory_order_release);
    computed_.fetch_add(1, std::memory_order_relaxed);
}

std::span<const double> FormFactorMatrix::row(std::size_t i) {
    std::call_once(once_[i], [&] {
        const auto start = std::chrono::steady_clock::now();
        computeRowInto(i);
        seconds_.fetch_add(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    });
    return {rows_[i].data(), rows_.size()};
}

std::size_t FormFactorMatrix::rowsComputed() const { return computed_.load(); }

void FormFactorMatrix::adoptRows(FormFactorMatrix& from, const std::function<bool(std::size_t)>& keep) {
    if (from.size() != size()) throw std::logic_error("adoptRows: the matrices have different sizes");
    for (std::size_t i = 0; i < size(); ++i) {
        if (!from.hasRow(i) || !keep(i)) continue;
        std::call_once(once_[i], [&] {
            rows_[i] = std::move(from.rows_[i]);
            ready_[i].store(true, std::memory_order_release);
            computed_.fetch_add(1, std::memory_order_relaxed);
        });
        from.ready_[i].store(false);  // moved out: `from` is not read again
    }
}

void FormFactorMatrix::computeAll(const std::function<bool(std::size_t)>& wanted) {
    const auto start = std::chrono::steady_clock::now();
    const std::size_t n = rows_.size();
    std::atomic<std::size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            context_.throwIfCancelled();
            if (!wanted || wanted(i)) std::call_once(once_[i], [&] { computeRowInto(i); });
            const std::size_t d = done.fetch_add(1) + 1;
            if (d % 16 == 0 || d == n) context_.report("form factors", double(d) / double(n));
        }
    });
    seconds_.fetch_add(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

void FormFactorMatrix::computeRows(std::span<const std::size_t> wanted) {
    const auto start = std::chrono::steady_clock::now();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, wanted.size(), 1), [&](const auto& range) {
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
            context_.throwIfCancelled();
            std::call_once(once_[wanted[k]], [&] { computeRowInto(wanted[k]); });
        }
    });
    seconds_.fetch_add(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

}  // namespace rad
