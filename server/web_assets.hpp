#pragma once
// The preview page's files (server/web), embedded in dot3d at build time so it serves them with
// nothing installed beside it and works offline.

#include <string_view>
#include <vector>

namespace dot3::server {

struct WebFile {
    std::string_view name; ///< "index.html", "app.js", "app.css"
    std::string_view bytes;
};

const std::vector<WebFile> &web_files();

} // namespace dot3::server
