#pragma once
// Quoting outside text in an error message: a short excerpt with control and non-ASCII bytes
// escaped, so a 10 MB token or an escape sequence never reaches the terminal whole. Edge code.
#include <cstddef>
#include <string>
#include <string_view>

namespace ns {

/// At most `max` characters of s ("..." appended when cut), '\\' and '"' escaped, bytes below
/// 0x20 or from 0x7F as \xNN.
std::string shortText(std::string_view s, std::size_t max = 40);
/// s whole, with only the bytes below 0x20 or from 0x7F written as \xNN (a message that quotes
/// input, like the JSON parser's "last read: '...'", never puts a raw byte on the terminal).
std::string escapedBytes(std::string_view s);

} // namespace ns
