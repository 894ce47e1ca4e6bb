#include "notes.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>

namespace dot3::server {

std::vector<std::string> cap_notes(std::vector<std::string> notes) {
    constexpr std::size_t kMaxNotes = 32, kMaxLength = 300;
    // A sheet's cells each say what their render said: once is enough.
    std::vector<std::string> unique;
    for (auto &n : notes) {
        if (std::find(unique.begin(), unique.end(), n) == unique.end()) {
            unique.push_back(std::move(n));
        }
    }
    notes = std::move(unique);
    if (notes.size() > kMaxNotes) {
        const std::size_t rest = notes.size() - (kMaxNotes - 1);
        notes.resize(kMaxNotes - 1);
        notes.push_back("... and " + std::to_string(rest) + " more notes");
    }
    for (auto &n : notes) {
        if (n.size() > kMaxLength) {
            n.resize(kMaxLength - 3);
            n += "...";
        }
    }
    return notes;
}

std::string notes_json(const std::vector<std::string> &notes) {
    return nlohmann::json(notes).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
}

std::vector<std::string> notes_from_json(std::string_view json) {
    const auto j = nlohmann::json::parse(json, nullptr, false);
    std::vector<std::string> out;
    if (!j.is_array()) {
        return out;
    }
    for (const auto &n : j) {
        if (n.is_string()) {
            out.push_back(n.get<std::string>());
        }
    }
    return out;
}

} // namespace dot3::server
