#pragma once
// Text helpers shared by the NRRD and MetaImage header parsers (locale-independent numbers).
#include "core/text/result.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace ns::imaging {

/// `s` without leading and trailing blanks (space, tab, CR).
std::string_view trimBlanks(std::string_view s);
/// The lines of `text` up to `end`, split at '\n' (a trailing '\r' removed).
std::vector<std::string_view> splitLines(std::string_view text);
/// Blank-separated decimal numbers, exactly `count` of them (0: any number >= 1); the error
/// names the field and quotes the token.
Result<std::vector<double>> numbersIn(std::string_view text, std::size_t count, const std::string& field);
/// NRRD vectors "(a,b,c) (d,e,f) none ...": each group's numbers; "none" gives an empty group.
Result<std::vector<std::vector<double>>> vectorsIn(std::string_view text, const std::string& field);
/// Lower-case ASCII copy.
std::string lowerAscii(std::string_view s);

} // namespace ns::imaging
