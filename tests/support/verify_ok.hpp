#pragma once
// QVERIFY for an ns::Status or ns::Result: on failure the test log shows the error's message.
#include "core/text/result.hpp"

#include <QTest>

#define NS_VERIFY_OK(expr)                                                                                             \
    do {                                                                                                               \
        const auto& nsVerifyOk_ = (expr);                                                                              \
        QVERIFY2(nsVerifyOk_.ok(), nsVerifyOk_.ok() ? "" : nsVerifyOk_.error().message().c_str());                     \
    } while (false)

#include <stdexcept>
#include <string>
#include <utility>

namespace ns::test {

/// The value of a Result the test needs to go on; throws std::runtime_error with the Error's
/// message otherwise (the test fails with it, as support's readTrace does).
template <class T> T valueOf(Result<T> result)
{
    if (!result) throw std::runtime_error(result.error().message());
    return std::move(result).value();
}

/// A Status the test needs to go on: as valueOf, for calls without a value.
inline void require(const Status& status)
{
    if (!status) throw std::runtime_error(status.error().message());
}

/// The message of a Status's or a Result's Error; empty when it is ok.
template <class R> std::string errorText(const R& result)
{
    return result ? std::string() : result.error().message();
}

} // namespace ns::test
