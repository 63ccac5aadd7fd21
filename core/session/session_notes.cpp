#include "core/session/session_notes.hpp"

#include "core/text/number_text.hpp"

#include <string_view>

namespace ns {

std::vector<std::string> notePieces(const std::string& prefix, const std::string& text)
{
    constexpr std::size_t kRoom = sizeof(SessionEvent::reason) - 1;
    const std::string more = prefix + "... ";
    std::vector<std::string> pieces;
    std::string rest = text;
    for (bool first = true; first || !rest.empty(); first = false) {
        std::string piece = first ? prefix : more;
        const std::size_t room = kRoom > piece.size() ? kRoom - piece.size() : 1;
        std::size_t cut = rest.size();
        if (cut > room) { // after the last space that fits (kept: the pieces join back by concatenation)
            const std::size_t space = rest.rfind(' ', room - 1);
            cut = space == std::string::npos || space == 0 ? room : space + 1;
        }
        piece += rest.substr(0, cut);
        rest.erase(0, cut);
        pieces.push_back(std::move(piece));
    }
    return pieces;
}

std::vector<JoinedNote> joinedNotes(const std::vector<SessionEvent>& events, const std::string& prefix)
{
    const std::string more = prefix + "... ";
    std::vector<JoinedNote> out;
    for (const SessionEvent& e : events) {
        if (e.kind != SessionEventKind::Note) continue;
        const std::string_view reason(e.reason);
        if (reason.starts_with(more) && !out.empty()) {
            out.back().text += reason.substr(more.size());
        } else if (reason.starts_with(prefix)) {
            out.push_back({e.time, std::string(reason.substr(prefix.size()))});
        }
    }
    return out;
}

ImageGuidanceRecord imageGuidanceOf(const std::vector<SessionEvent>& events)
{
    ImageGuidanceRecord r;
    const auto parse = [&r](const JoinedNote& n, const char* what) -> std::optional<Json> {
        if (Result<Json> j = parseJsonText(n.text, what); j && j->is_object()) return std::move(*j);
        r.problems.push_back(std::string(what) + " at " + formatDecimal(n.time) + " s does not parse");
        return std::nullopt;
    };
    const std::vector<JoinedNote> plans = joinedNotes(events, kImagePlanNote);
    const std::vector<JoinedNote> regs = joinedNotes(events, kImageRegistrationNote);
    r.plans = static_cast<int>(plans.size());
    if (!plans.empty()) {
        r.plan = parse(plans.back(), "image plan");
        r.planTime = plans.back().time;
    }
    for (const JoinedNote& n : regs) {
        if (r.plan && n.time > r.planTime) break; // the registration the plan was made under
        if (auto j = parse(n, "image registration")) {
            r.registration = std::move(j);
            r.registrationTime = n.time;
        }
    }
    return r;
}

} // namespace ns
