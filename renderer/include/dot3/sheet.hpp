#pragma once
// Renders that answer several cells: an animation's frames (`frames`), named views (`views`) and
// turntables (`turntable`), laid out as one sheet image (cells row by row, a gap between them, an
// optional caption under each) or encoded as one animated image (`animated`).
//
// A views or turntable cell is exactly the single render of its camera at the cell's size (one
// render() each, sharing the prepared geometry); a frames cell is the frame sheet's (one draw of
// every frame, one camera for the whole animation: equal to the single render at that time).

#include "dot3/render.hpp"

#include <array>
#include <string>
#include <vector>

namespace dot3 {

/// What several-cell render the options ask for (none: one image).
enum class SheetKind { none, frames, views, turntable };
SheetKind sheet_kind(const RenderOptions &options);

/// A sheet's largest side in pixels.
inline constexpr int kMaxSheetSide = 4096;
/// A caption's height: 2 pixels free, the 5x7 font's 7 rows, 2 pixels free.
inline constexpr int kCaptionHeight = 11;

/// Where a sheet's cells go.
struct SheetLayout {
    SheetKind kind = SheetKind::none;
    int cells = 1, columns = 1, rows = 1;
    int cell_width = 0, cell_height = 0;
    int gap = 0;               ///< pixels between cells, across and down
    int caption = 0;           ///< pixels under each cell for its label; 0: no labels
    int width = 0, height = 0; ///< the sheet's (animated: one frame's, the cell's)
    bool animated = false;     ///< one cell a frame of an animated image, no sheet
    /// One image or the single-pass frame sheet (frames without gap, labels or animation):
    /// render() draws it whole.
    bool single_pass() const {
        return kind == SheetKind::none ||
               (kind == SheetKind::frames && gap == 0 && caption == 0 && !animated);
    }
};

/// The layout of `options`: columns (default ceil(sqrt(cells))), the gap (default 4 for views,
/// else 0), the captions (default on for views, else off). Errors: invalid_argument for options
/// that contradict each other (views with turntable or frames, turntable with frames, views or
/// turntable with an exact or the asset's camera, animated with nothing to animate); too_large
/// for a sheet past kMaxSheetSide a side, naming its size.
Result<SheetLayout> sheet_layout(const RenderOptions &options);

/// One cell: its image (as render() returns it) and its caption.
struct SheetCell {
    Image image;
    std::string label; ///< e.g. "ISO", "YAW 45", "3/8"
};

/// Renders every cell of a several-cell request (sheet_layout's checks first). stats, when
/// given, sums the cells' work.
Result<std::vector<SheetCell>> render_cells(RenderContext &context, const Scene &scene,
                                            const RenderOptions &options,
                                            RenderStats *stats = nullptr,
                                            const PreparedGeometry *geometry = nullptr);

/// Lays cells out as `layout` says, the gaps and captions filled with the background (as the
/// renderer clears to it), each label centred under its cell in the built-in 5x7 font (upper
/// case, digits, ". - /", clipped to the cell).
Image compose_sheet(const std::vector<SheetCell> &cells, const SheetLayout &layout,
                    const RenderOptions &options);

/// The colour (premultiplied RGBA8, as render() returns pixels) a render clears to: the
/// background for the shaded view, transparent black for debug views.
std::array<std::uint8_t, 4> background_pixel(const RenderOptions &options);

/// Draws `text` in the 5x7 font with its top left at (x, y), clipped to [x, x_end); characters
/// it lacks are blank. Returns the width it would take (6 pixels a character, less one).
int draw_label(Image &image, int x, int y, int x_end, std::string_view text,
               const std::array<std::uint8_t, 4> &colour);

/// A render's whole answer, encoded: one image (render() and encode_image), a sheet, or (with
/// options.animated) an animation (encode_animation). Errors as render() and encode_image;
/// invalid_argument for an animation in JPEG. encode_ms, when given, gets the encoding's time.
Result<std::vector<std::uint8_t>>
render_answer(RenderContext &context, const Scene &scene, const RenderOptions &options,
              const EncodeOptions &encoding, RenderStats *stats = nullptr,
              const PreparedGeometry *geometry = nullptr, double *encode_ms = nullptr);

} // namespace dot3
