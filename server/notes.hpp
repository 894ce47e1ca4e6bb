#pragma once
// An answer's notes: what a render or a tangents run skipped, decoded or read leniently (a bad
// optional glTF field dropped, points skipped, a variant chosen). They travel as the
// X-Dot3-Notes header, a JSON array of strings, and in an async job's status.

#include <string>
#include <string_view>
#include <vector>

namespace dot3::server {

inline constexpr std::string_view kNotesHeader = "X-Dot3-Notes";

/// Each note once, at most 32 notes, each at most 300 characters; past that one last note counts
/// the rest, so a file with a note per primitive cannot make an unbounded header.
std::vector<std::string> cap_notes(std::vector<std::string> notes);

/// The notes as a JSON array of ASCII (non-ASCII escaped, invalid UTF-8 replaced), fit for a
/// header value.
std::string notes_json(const std::vector<std::string> &notes);

/// notes_json read back; empty for anything that is not an array of strings.
std::vector<std::string> notes_from_json(std::string_view json);

} // namespace dot3::server
