#pragma once
// Longer texts in a session's Note events (an event's reason holds 119 bytes): a text goes into
// notes "PREFIX TEXT...", "PREFIX... REST", cut after a space where there is one and nothing
// dropped, and is read back whole (joinedNotes). The image guidance's records (issue 12) are JSON texts
// under the prefixes "image plan " and "image registration ": imageGuidanceOf() reads them.
#include "core/config/json_reader.hpp"
#include "core/session/session_types.hpp"

#include <optional>
#include <string>
#include <vector>

namespace ns {

class SessionReader;

inline constexpr const char* kImagePlanNote = "image plan ";
inline constexpr const char* kImageRegistrationNote = "image registration ";

/// The reasons of the notes that carry `text` under `prefix` ("navigation link "): the first
/// PREFIX + the text's start, the rest PREFIX + "... " + what follows, each at most 119 bytes, cut
/// after a space where there is one (kept), nothing dropped (an empty text: one note, the prefix).
std::vector<std::string> notePieces(const std::string& prefix, const std::string& text);

struct JoinedNote {
    double time = 0;  ///< s, the first piece's
    std::string text; ///< without the prefix, the pieces joined
};
/// The texts notePieces() wrote under `prefix`, in event order, each with its continuations.
std::vector<JoinedNote> joinedNotes(const std::vector<SessionEvent>& events, const std::string& prefix);

struct ImageGuidanceRecord {
    double planTime = 0, registrationTime = 0; ///< s
    std::optional<Json> plan;                  ///< the latest "image plan" (null: none recorded)
    std::optional<Json> registration;          ///< the registration it used: the latest before it (else the latest)
    int plans = 0;                             ///< how many plans were recorded
    std::vector<std::string> problems;         ///< records that do not parse (named by their time)
};
/// The session's image plan and its registration (core/session's notes, written by the console).
ImageGuidanceRecord imageGuidanceOf(const std::vector<SessionEvent>& events);

} // namespace ns
