#pragma once
// For the benchmarks' set-up: the value of an ns::Result (or an ns::Status that must be ok), or
// the benchmark ends with the error's message (a benchmark has no test framework to fail in).
#include "core/text/result.hpp"

#include <cstdio>
#include <cstdlib>
#include <utility>

namespace ns::bench {

inline void require(const Status& status)
{
    if (status) return;
    std::fprintf(stderr, "benchmark set-up failed: %s\n", status.error().message().c_str());
    std::exit(1);
}

template <class T> T valueOf(Result<T> result)
{
    if (!result) require(result.error());
    return std::move(result).value();
}

} // namespace ns::bench
