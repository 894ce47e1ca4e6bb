#pragma once
// dot3's request vocabulary: every render parameter, written once. Each row gives a parameter's
// name in the HTTP query, its CLI flag, its key in the scene document (docs/scene-document.md), its
// type, range, default and help. dot3d's query parser and OpenAPI document, apply_overrides, the
// scene document's option keys, and `dot3 render`'s flags and --help all come from this table
// (tests/renderer/parameters_test.cpp checks that they agree).

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>

namespace dot3 {

/// How a parameter's value is written. In the query and on the command line every value is
/// text; in the scene document it is JSON.
enum class ParameterType {
    integer,   ///< a whole number in [min, max]; where `values` is not empty, one of those only
    number,    ///< a finite number in [min, max]
    numbers,   ///< `count` finite numbers, each in [min, max]; text "x,y,z", JSON [x, y, z]
    direction, ///< 3 numbers as `numbers`, not all zero, read as the unit vector along them
    choice,    ///< one of `values`; JSON: a string
    choices,   ///< 1..`count` of `values`, repeats allowed; text "a,b,c", JSON ["a", "b", "c"]
    colour,    ///< `count` channels (3: RGB, 4: RGBA). Text: hex RRGGBB (or RRGGBBAA where count
               ///< is 4), sRGB, '#' optional, alpha 1 when left out. JSON: `count` linear numbers
               ///< in [min, max]. Either way the value is linear.
    name,      ///< a non-empty string; JSON also a non-negative integer (an index)
    boolean,   ///< true or false
};

/// No bound: any finite number.
inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();

/// One parameter. Where it may appear is where it has a spelling: a query name, a CLI flag, a
/// document key path; an empty one means it does not appear there.
struct Parameter {
    std::string_view name = {}; ///< query parameter (snake_case), e.g. "light_color"
    std::string_view flag = {}; ///< `dot3 render` flag: "--" and the name in kebab-case
    std::string_view document =
        {}; ///< scene document key path, e.g. "output.width" ($.output.width)
    ParameterType type = ParameterType::name;
    int count = 1;                                 ///< numbers: how many; colour: channels
    double min = -kUnbounded, max = kUnbounded;    ///< integer, number, numbers, colour (JSON)
    std::span<const std::string_view> values = {}; ///< choice: the values; integer: the only ones
    std::string_view metavar = {};                 ///< the value's placeholder in --help, e.g. "N"
    std::string_view fallback = {}; ///< the default, as --help and OpenAPI say it; empty: unsaid
    std::string_view example = {};  ///< a valid value, as text
    std::string_view help = {};     ///< what it does, a phrase
    std::string_view needs = {};    ///< document: another key path that must be given beside it
    /// Text: this word, alone or with ":N" (N an index), is taken too (camera=asset, asset:1).
    std::string_view word = {};
};

/// Every parameter. Rows with a document key come in the order the scene document reads them
/// (each document object's keys together); --help and OpenAPI list the rest in this order too.
std::span<const Parameter> parameters();

/// The query parameter called `name` (also the name of its request override), or nullptr.
const Parameter *find_parameter(std::string_view name);

/// The parameter's help with its values or range and its default, e.g. "output width in pixels
/// (1..4096, default 512)": what `dot3 render --help` and the OpenAPI document say.
std::string describe(const Parameter &parameter);

} // namespace dot3
