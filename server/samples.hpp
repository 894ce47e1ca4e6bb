#pragma once
// Built-in sample scenes for the preview page (GET /v1/samples, /v1/samples/{name}).

#include <string>
#include <vector>

namespace dot3::server {

struct Sample {
    std::string name; ///< URL name, e.g. "bumpy-sphere"
    std::string title;
    std::string description;
    std::string document; ///< a scene document (JSON text)
};

const std::vector<Sample> &samples();

} // namespace dot3::server
