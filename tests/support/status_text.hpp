#pragma once
// Tests that compare error texts: the message of a failed ns::Status, "" for success.
#include "core/text/result.hpp"

#include <string>

namespace ns::test {

inline std::string statusText(const Status& s)
{
    return s.ok() ? std::string() : s.error().message();
}

} // namespace ns::test
