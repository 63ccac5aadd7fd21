#pragma once
// Comparing the project's enums in Qt Test. Do not QCOMPARE them directly: QTest calls
// toString(value) unqualified, argument-dependent lookup finds ns::toString (which returns a
// static string), and QTest then delete[]s it when a comparison fails: a crash instead of a
// message. This compares and prints through the project's own toString.
#include <QtTest>
#include <string>

#define NS_COMPARE_STATE(actual, expected)                                                                             \
    do {                                                                                                               \
        const auto nsActual_ = (actual);                                                                               \
        const auto nsExpected_ = (expected);                                                                           \
        QVERIFY2(nsActual_ == nsExpected_,                                                                             \
                 (std::string(#actual " is ") + toString(nsActual_) + ", expected " + toString(nsExpected_)).c_str()); \
    } while (false)
