#pragma once
// QVERIFY for an ns::Status or ns::Result: on failure the test log shows the error's message.
#include "core/text/result.hpp"

#include <QTest>

#define NS_VERIFY_OK(expr)                                                                                             \
    do {                                                                                                               \
        const auto& nsVerifyOk_ = (expr);                                                                              \
        QVERIFY2(nsVerifyOk_.ok(), nsVerifyOk_.ok() ? "" : nsVerifyOk_.error().message().c_str());                     \
    } while (false)
