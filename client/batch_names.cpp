#include "batch_names.hpp"

#include <algorithm>
#include <iterator>

namespace dot3::client {

namespace {

std::string known_placeholders() {
    std::string out;
    for (std::string_view p : kNamePlaceholders) {
        out += (out.empty() ? "{" : ", {") + std::string(p) + "}";
    }
    return out;
}

} // namespace

Result<NameTemplate> NameTemplate::parse(std::string_view text) {
    NameTemplate out;
    out.text_ = std::string(text);
    if (text.empty()) {
        return Error{ErrorCode::invalid_argument, "--name must not be empty"};
    }
    std::string literal;
    for (std::size_t i = 0; i < text.size(); ++i) {
        if (text[i] == '}') {
            return Error{ErrorCode::invalid_argument,
                         "--name '" + out.text_ + "' has a '}' outside a placeholder"};
        }
        if (text[i] != '{') {
            literal += text[i];
            continue;
        }
        const std::size_t close = text.find('}', i);
        const std::string_view inside =
            close == std::string_view::npos ? text.substr(i) : text.substr(i + 1, close - i - 1);
        const auto *found =
            std::find(std::begin(kNamePlaceholders), std::end(kNamePlaceholders), inside);
        if (close == std::string_view::npos || found == std::end(kNamePlaceholders)) {
            return Error{
                ErrorCode::invalid_argument,
                "--name '" + out.text_ + "': unknown placeholder '{" +
                    std::string(close == std::string_view::npos ? inside.substr(1) : inside) +
                    (close == std::string_view::npos ? "' (no closing brace)" : "}'") +
                    "; the placeholders are " + known_placeholders()};
        }
        if (!literal.empty()) {
            out.pieces_.push_back({std::move(literal), -1});
            literal.clear();
        }
        out.pieces_.push_back({"", int(found - std::begin(kNamePlaceholders))});
        i = close;
    }
    if (!literal.empty()) {
        out.pieces_.push_back({std::move(literal), -1});
    }
    return out;
}

std::string NameTemplate::expand(const NameFields &fields) const {
    std::string out;
    for (const Piece &piece : pieces_) {
        switch (piece.placeholder) {
        case -1: out += piece.literal; break;
        case 0: out += fields.name; break;
        case 1: out += std::to_string(fields.index); break;
        case 2: out += fields.view; break;
        case 3: out += fields.format; break;
        case 4: out += fields.ext; break;
        default: out += fields.size.empty() ? "{size}" : fields.size; break;
        }
    }
    return out;
}

bool NameTemplate::uses(std::string_view placeholder) const {
    return std::any_of(pieces_.begin(), pieces_.end(), [&](const Piece &piece) {
        return piece.placeholder >= 0 &&
               kNamePlaceholders[std::size_t(piece.placeholder)] == placeholder;
    });
}

Status check_inside_out(const std::string &name) {
    if (name.empty() || name.front() == '/') {
        return Error{ErrorCode::invalid_argument,
                     "--name makes '" + name + "', which is not a relative path inside --out"};
    }
    std::size_t start = 0;
    while (start <= name.size()) {
        const std::size_t slash = std::min(name.find('/', start), name.size());
        const std::string_view part = std::string_view(name).substr(start, slash - start);
        if (part.empty() || part == "." || part == "..") {
            return Error{
                ErrorCode::invalid_argument,
                "--name makes '" + name + "', which " +
                    (part == ".." ? "escapes --out" : "has an empty or '.' path component")};
        }
        start = slash + 1;
    }
    return Ok{};
}

} // namespace dot3::client
