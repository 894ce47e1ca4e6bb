#pragma once
// `dot3 batch --name TEMPLATE`: the names of the files a batch writes, built from a template of
// placeholders ({name}_{view}.{ext}), and the checks that keep them inside --out.

#include "dot3/result.hpp"

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace dot3::client {

/// The placeholders a name template may hold, each in braces: the input's stem, its position
/// among the folder's inputs (from 1), the view (a preset's name, or yaw<Y>_pitch<P>), the format
/// (png, jpeg, webp), its extension without the dot (png, jpg, webp), and the image's size
/// (<width>x<height>, of the image written).
inline constexpr std::string_view kNamePlaceholders[] = {"name",   "index", "view",
                                                         "format", "ext",   "size"};

/// What one output's placeholders stand for.
struct NameFields {
    std::string name;      ///< the input's file name without its extension
    std::size_t index = 0; ///< the input's position among the folder's, from 1
    std::string view;      ///< "front", "iso"..., or "yaw30_pitch15"
    std::string format;    ///< "png", "jpeg" or "webp"
    std::string ext;       ///< "png", "jpg" or "webp"
    std::string size;      ///< "256x256"; empty while the image is not rendered yet
};

/// A parsed --name template: literal text and placeholders.
class NameTemplate {
  public:
    /// Parses `text`. invalid_argument for a placeholder not in kNamePlaceholders, a brace
    /// outside a placeholder, or an empty template.
    static Result<NameTemplate> parse(std::string_view text);

    /// The name with each placeholder replaced by its field; {size} stays "{size}" while
    /// `fields.size` is empty (so names compared before rendering collide whenever they could).
    std::string expand(const NameFields &fields) const;

    /// Whether the template holds {placeholder}.
    bool uses(std::string_view placeholder) const;

    const std::string &text() const { return text_; }

  private:
    struct Piece {
        std::string literal;  ///< text written as is
        int placeholder = -1; ///< an index into kNamePlaceholders, or -1 for a literal
    };
    std::string text_;
    std::vector<Piece> pieces_;
};

/// Checks that an expanded name stays inside the output folder: relative, no "." or ".."
/// component, no empty component (a trailing or doubled '/'). invalid_argument naming it.
Status check_inside_out(const std::string &name);

} // namespace dot3::client
