#include "body.hpp"

#include "dot3/parameters.hpp"
#include "dot3/uri.hpp"

#include <algorithm>
#include <cctype>

namespace dot3::server {

namespace {

std::string lower(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return out;
}

std::string trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
        s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
        s.remove_suffix(1);
    return std::string(s);
}

// A header parameter such as boundary=... or name="..." (case-insensitive name).
// Whether s is well-formed UTF-8 (no overlong forms, surrogates or code points past U+10FFFF): a
// file name is stored, listed and echoed in JSON, which holds only UTF-8.
bool is_utf8(std::string_view s) {
    for (std::size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        const std::size_t n = c < 0x80           ? 1
                              : (c >> 5) == 0x6  ? 2
                              : (c >> 4) == 0xe  ? 3
                              : (c >> 3) == 0x1e ? 4
                                                 : 0;
        if (n == 0 || i + n > s.size()) {
            return false;
        }
        std::uint32_t cp = n == 1 ? c : c & (0x7f >> n);
        for (std::size_t k = 1; k < n; ++k) {
            const auto b = static_cast<unsigned char>(s[i + k]);
            if ((b & 0xc0) != 0x80) {
                return false;
            }
            cp = (cp << 6) | (b & 0x3f);
        }
        const std::uint32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
        if (cp < least[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
            return false;
        }
        i += n;
    }
    return true;
}

std::string header_param(std::string_view header, std::string_view name) {
    const std::string h = lower(header);
    const std::string key = lower(name) + "=";
    std::size_t at = 0;
    while ((at = h.find(key, at)) != std::string::npos) {
        if (at == 0 || h[at - 1] == ';' || h[at - 1] == ' ') {
            break;
        }
        at += key.size();
    }
    if (at == std::string::npos) {
        return "";
    }
    std::string_view v = header.substr(at + key.size());
    if (!v.empty() && v.front() == '"') {
        v.remove_prefix(1);
        return std::string(v.substr(0, v.find('"')));
    }
    return trim(v.substr(0, v.find(';')));
}

constexpr std::uint8_t kGlbMagic[4] = {'g', 'l', 'T', 'F'};

} // namespace

AssetQuery split_asset(std::string_view query) {
    AssetQuery out;
    while (!query.empty()) {
        const std::size_t end = std::min(query.find('&'), query.size());
        const std::string_view pair = query.substr(0, end);
        query = end == query.size() ? std::string_view() : query.substr(end + 1);
        if (pair.substr(0, pair.find('=')) == "asset") {
            out.asset = std::string(pair.size() > 6 ? pair.substr(6) : std::string_view());
        } else if (!pair.empty()) {
            if (!out.rest.empty()) {
                out.rest += '&';
            }
            out.rest.append(pair);
        }
    }
    return out;
}

Result<std::map<std::string, std::string, std::less<>>>
parse_query(std::string_view query, std::span<const std::string_view> also) {
    std::map<std::string, std::string, std::less<>> out;
    std::size_t start = 0;
    while (start < query.size()) {
        std::size_t end = query.find('&', start);
        if (end == std::string_view::npos) {
            end = query.size();
        }
        const std::string_view item = query.substr(start, end - start);
        start = end + 1;
        if (item.empty()) {
            continue;
        }
        const auto eq = item.find('=');
        auto key_text = percent_decode(item.substr(0, eq), PlusMeans::space, "the query");
        if (!key_text) {
            return key_text.error();
        }
        auto value_text = eq == std::string_view::npos
                              ? Result<std::string>(std::string())
                              : percent_decode(item.substr(eq + 1), PlusMeans::space, "the query");
        if (!value_text) {
            return value_text.error();
        }
        const std::string &key = key_text.value();
        const std::string &value = value_text.value();
        if (find_parameter(key) == nullptr &&
            std::find(also.begin(), also.end(), key) == also.end()) {
            return Error{ErrorCode::invalid_argument, "unknown query parameter '" + key + "'"};
        }
        out[key] = value;
    }
    return out;
}

Status check_content_type(std::string_view content_type_header) {
    const std::string content_type =
        lower(trim(content_type_header.substr(0, content_type_header.find(';'))));
    if (content_type == "application/json" || content_type == "model/gltf-binary" ||
        content_type == "model/gltf+json") {
        return Ok{};
    }
    if (content_type != "multipart/form-data") {
        return Error{ErrorCode::unsupported_format,
                     "Content-Type must be application/json, model/gltf-binary, model/gltf+json or "
                     "multipart/form-data, not '" +
                         std::string(content_type_header) + "'"};
    }
    const std::string boundary = header_param(content_type_header, "boundary");
    if (boundary.empty() || boundary.size() > 200) {
        return Error{ErrorCode::malformed, "multipart/form-data needs a boundary"};
    }
    return Ok{};
}

Result<JobInput> decode_body(std::string_view content_type_header, std::string body) {
    if (auto s = check_content_type(content_type_header); !s) {
        return s.error();
    }
    const std::string content_type =
        lower(trim(content_type_header.substr(0, content_type_header.find(';'))));
    JobInput job;
    if (content_type == "application/json") {
        job.kind = JobInput::Kind::scene_document;
        job.body.assign(body.begin(), body.end());
        return job;
    }
    if (content_type == "model/gltf-binary") {
        job.kind = JobInput::Kind::glb;
        job.body.assign(body.begin(), body.end());
        return job;
    }
    if (content_type == "model/gltf+json") {
        job.kind = JobInput::Kind::gltf_json;
        job.body.assign(body.begin(), body.end());
        return job;
    }
    const std::string boundary = header_param(content_type_header, "boundary");
    const std::string delimiter = "--" + boundary;
    std::size_t at = body.find(delimiter);
    bool have_model = false;
    while (at != std::string::npos) {
        at += delimiter.size();
        if (body.compare(at, 2, "--") == 0) {
            break; // the closing delimiter
        }
        if (body.compare(at, 2, "\r\n") != 0) {
            return Error{ErrorCode::malformed, "multipart: a delimiter is not followed by CRLF"};
        }
        at += 2;
        const std::size_t headers_end = body.find("\r\n\r\n", at);
        if (headers_end == std::string::npos) {
            return Error{ErrorCode::malformed, "multipart: a part has no end of headers"};
        }
        std::string name, filename, type;
        std::string_view headers(body.data() + at, headers_end - at);
        while (!headers.empty()) {
            const auto eol = headers.find("\r\n");
            const std::string_view line = headers.substr(0, eol);
            headers = eol == std::string_view::npos ? std::string_view() : headers.substr(eol + 2);
            const auto colon = line.find(':');
            if (colon == std::string_view::npos) {
                continue;
            }
            const std::string key = lower(trim(line.substr(0, colon)));
            const std::string_view value = line.substr(colon + 1);
            if (key == "content-disposition") {
                name = header_param(value, "name");
                filename = header_param(value, "filename");
            } else if (key == "content-type") {
                type = lower(trim(value));
            }
        }
        const std::size_t data_start = headers_end + 4;
        const std::size_t next = body.find("\r\n" + delimiter, data_start);
        if (next == std::string::npos) {
            return Error{ErrorCode::malformed, "multipart: the body ends inside a part"};
        }
        std::string data = body.substr(data_start, next - data_start);
        at = next + 2;
        if (name == "scene") {
            job.scene = std::move(data);
        } else if (name == "model") {
            have_model = true;
            const bool glb = data.size() >= 4 && std::equal(kGlbMagic, kGlbMagic + 4, data.begin());
            job.kind = glb ? JobInput::Kind::glb : JobInput::Kind::gltf_json;
            job.body.assign(data.begin(), data.end());
        } else if (name == "environment") {
            // A user environment (an .hdr), decoded with the request's limits when it renders.
            job.environment.assign(data.begin(), data.end());
        } else if (!filename.empty()) {
            if (!is_utf8(filename)) {
                return Error{ErrorCode::malformed,
                             "multipart: part '" + name + "' has a filename that is not UTF-8"};
            }
            job.files[filename].assign(data.begin(), data.end());
        } else {
            return Error{ErrorCode::malformed,
                         "multipart: part '" + name +
                             "' is neither scene, model, environment nor a named file"};
        }
    }
    if (!have_model) {
        if (job.scene) {
            // A scene document alone, as a part.
            job.kind = JobInput::Kind::scene_document;
            job.body.assign(job.scene->begin(), job.scene->end());
            job.scene.reset();
            return job;
        }
        return Error{ErrorCode::malformed, "multipart: no model part"};
    }
    return job;
}

} // namespace dot3::server
