#include "core/imaging/header_text.hpp"

#include "core/text/number_text.hpp"

#include <limits>

namespace ns::imaging {

std::string_view trimBlanks(std::string_view s)
{
    const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
    while (!s.empty() && blank(s.front()))
        s.remove_prefix(1);
    while (!s.empty() && blank(s.back()))
        s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> splitLines(std::string_view text)
{
    std::vector<std::string_view> lines;
    while (!text.empty()) {
        const std::size_t nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines.push_back(line);
        if (nl == std::string_view::npos) break;
        text.remove_prefix(nl + 1);
    }
    return lines;
}

std::string lowerAscii(std::string_view s)
{
    std::string out(s);
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return out;
}

namespace {

Result<double> numberToken(std::string_view token, const std::string& field)
{
    std::string reason;
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    const auto v =
        parseDecimal(token, -std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), &reason);
    if (!v) return Error{field, quoteToken(token) + " " + reason};
    return *v;
}

} // namespace

Result<std::vector<double>> numbersIn(std::string_view text, std::size_t count, const std::string& field)
{
    std::vector<double> out;
    std::size_t pos = 0;
    while (pos < text.size()) {
        while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t' || text[pos] == '\r'))
            ++pos;
        if (pos >= text.size()) break;
        std::size_t end = pos;
        while (end < text.size() && text[end] != ' ' && text[end] != '\t' && text[end] != '\r')
            ++end;
        auto v = numberToken(text.substr(pos, end - pos), field);
        if (!v) return v.error();
        out.push_back(*v);
        if (out.size() > 64) return Error{field, "has too many numbers"};
        pos = end;
    }
    if (out.empty()) return Error{field, "has no numbers"};
    if (count != 0 && out.size() != count)
        return Error{field, "has " + std::to_string(out.size()) + " numbers, expected " + std::to_string(count)};
    return out;
}

Result<std::vector<std::vector<double>>> vectorsIn(std::string_view text, const std::string& field)
{
    std::vector<std::vector<double>> groups;
    text = trimBlanks(text);
    while (!text.empty()) {
        if (text.substr(0, 4) == "none") {
            groups.emplace_back();
            text = trimBlanks(text.substr(4));
            continue;
        }
        if (text.front() != '(') return Error{field, "expected '(' or 'none' at " + quoteToken(text, 12)};
        const std::size_t close = text.find(')');
        if (close == std::string_view::npos) return Error{field, "a vector has no ')'"};
        std::vector<double> group;
        std::string_view inner = text.substr(1, close - 1);
        while (true) {
            const std::size_t comma = inner.find(',');
            auto v = numberToken(trimBlanks(inner.substr(0, comma)), field);
            if (!v) return v.error();
            group.push_back(*v);
            if (comma == std::string_view::npos) break;
            if (group.size() >= 16) return Error{field, "a vector has too many components"};
            inner.remove_prefix(comma + 1);
        }
        groups.push_back(std::move(group));
        if (groups.size() > 16) return Error{field, "has too many vectors"};
        text = trimBlanks(text.substr(close + 1));
    }
    return groups;
}

} // namespace ns::imaging
