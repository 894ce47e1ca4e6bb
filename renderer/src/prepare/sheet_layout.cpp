// Sheets (dot3/sheet.hpp) without GL: which cells a request asks for, where they go, and the
// sheet image made of them, with a caption under each in a built-in 5x7 pixel font.

#include "dot3/sheet.hpp"

#include "srgb.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace dot3 {

namespace {

// A 5x7 glyph: 7 rows, top first, the 5 low bits of each a row (bit 4 the leftmost pixel).
struct Glyph {
    char c;
    std::uint8_t rows[7];
};

// clang-format off
constexpr Glyph kFont[] = {
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}},
};
// clang-format on

const Glyph *glyph(char c) {
    const char upper = c >= 'a' && c <= 'z' ? char(c - 'a' + 'A') : c;
    for (const Glyph &g : kFont) {
        if (g.c == upper) {
            return &g;
        }
    }
    return nullptr;
}

int cells_of(const RenderOptions &o, SheetKind kind) {
    switch (kind) {
    case SheetKind::frames: return o.frames;
    case SheetKind::views: return int(o.views.size());
    case SheetKind::turntable: return o.turntable;
    case SheetKind::none: return 1;
    }
    return 1;
}

std::uint8_t to8(float v) {
    return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255));
}

} // namespace

SheetKind sheet_kind(const RenderOptions &o) {
    if (!o.views.empty()) {
        return SheetKind::views;
    }
    if (o.turntable > 0) {
        return SheetKind::turntable;
    }
    return o.frames > 0 ? SheetKind::frames : SheetKind::none;
}

Result<SheetLayout> sheet_layout(const RenderOptions &o) {
    const int asked = int(!o.views.empty()) + int(o.turntable > 0) + int(o.frames > 0);
    if (asked > 1) {
        return Error{ErrorCode::invalid_argument,
                     "views, turntable and frames each make a sheet of their own: ask for one"};
    }
    SheetLayout l;
    l.kind = sheet_kind(o);
    const bool orbit_only = l.kind == SheetKind::views || l.kind == SheetKind::turntable;
    if (orbit_only && (o.camera.position || o.asset_camera >= 0)) {
        return Error{ErrorCode::invalid_argument,
                     std::string(l.kind == SheetKind::views ? "views" : "turntable") +
                         " turn the orbit camera: not with an exact camera or camera=asset"};
    }
    if (o.animated && l.kind == SheetKind::none) {
        return Error{ErrorCode::invalid_argument,
                     "animated needs frames to animate: frames, turntable or views"};
    }
    l.animated = o.animated;
    l.cells = cells_of(o, l.kind);
    l.cell_width = o.width;
    l.cell_height = o.height;
    if (l.kind == SheetKind::none) {
        l.width = o.width;
        l.height = o.height;
        return l;
    }
    l.columns = o.columns > 0 ? std::min(o.columns, l.cells)
                              : int(std::ceil(std::sqrt(double(l.cells)) - 1e-9));
    l.rows = (l.cells + l.columns - 1) / l.columns;
    if (l.animated) {
        l.columns = l.rows = 1;
        l.width = o.width;
        l.height = o.height;
        return l;
    }
    const bool views = l.kind == SheetKind::views;
    l.gap = o.gap >= 0 ? o.gap : views ? 4 : 0;
    l.caption = (o.labels >= 0 ? o.labels == 1 : views) ? kCaptionHeight : 0;
    const long width = long(l.columns) * o.width + long(l.columns - 1) * l.gap;
    const long height = long(l.rows) * (o.height + l.caption) + long(l.rows - 1) * l.gap;
    if (width > kMaxSheetSide || height > kMaxSheetSide) {
        const long over = std::max(width, height) - kMaxSheetSide;
        return Error{ErrorCode::too_large,
                     "the sheet of " + std::to_string(l.cells) + " cells would be " +
                         std::to_string(width) + "x" + std::to_string(height) + " pixels, " +
                         std::to_string(over) + " over the " + std::to_string(kMaxSheetSide) +
                         " a side it may have (lower the size, the columns or the gap)"};
    }
    l.width = int(width);
    l.height = int(height);
    return l;
}

std::array<std::uint8_t, 4> background_pixel(const RenderOptions &o) {
    if (o.view != View::shaded) {
        return {0, 0, 0, 0};
    }
    // The renderer clears an sRGB target to the background premultiplied in sRGB (see
    // scene_renderer.cpp's premultiplied_clear): colour * alpha where 0 < alpha < 1.
    const float a = o.background[3];
    const float scale = a > 0 && a < 1 ? a : 1;
    std::array<std::uint8_t, 4> px{};
    for (std::size_t c = 0; c < 3; ++c) {
        px[c] = to8(detail::linear_to_srgb(std::clamp(o.background[c], 0.0f, 1.0f)) * scale);
    }
    px[3] = to8(a);
    return px;
}

int draw_label(Image &image, int x, int y, int x_end, std::string_view text,
               const std::array<std::uint8_t, 4> &colour) {
    for (std::size_t i = 0; i < text.size(); ++i) {
        const Glyph *g = glyph(text[i]);
        const int gx = x + int(i) * 6;
        for (int row = 0; g != nullptr && row < 7; ++row) {
            for (int col = 0; col < 5; ++col) {
                const int px = gx + col, py = y + row;
                if ((g->rows[row] >> (4 - col) & 1) == 0 || px < 0 || px >= x_end ||
                    px >= image.width || py < 0 || py >= image.height) {
                    continue;
                }
                const std::size_t p = (std::size_t(py) * image.width + std::size_t(px)) * 4;
                std::copy(colour.begin(), colour.end(), image.rgba.begin() + std::ptrdiff_t(p));
                for (std::size_t c = 0; c < 4 && !image.rgba16.empty(); ++c) {
                    image.rgba16[p + c] = std::uint16_t(colour[c] * 257);
                }
            }
        }
    }
    return text.empty() ? 0 : int(text.size()) * 6 - 1;
}

Image compose_sheet(const std::vector<SheetCell> &cells, const SheetLayout &l,
                    const RenderOptions &o) {
    Image sheet;
    sheet.width = l.width;
    sheet.height = l.height;
    const auto fill = background_pixel(o);
    sheet.rgba.resize(std::size_t(l.width) * std::size_t(l.height) * 4);
    for (std::size_t p = 0; p < sheet.rgba.size(); p += 4) {
        std::copy(fill.begin(), fill.end(), sheet.rgba.begin() + std::ptrdiff_t(p));
    }
    // Cells read back at 16 bits (raw views at bit_depth 16) make a 16-bit sheet as well.
    const std::size_t used = std::min(cells.size(), std::size_t(std::max(l.cells, 0)));
    const bool wide =
        used > 0 &&
        std::all_of(cells.begin(), cells.begin() + std::ptrdiff_t(used), [](const SheetCell &c) {
            return !c.image.rgba16.empty() && c.image.rgba16.size() == c.image.rgba.size();
        });
    if (wide) {
        sheet.rgba16.resize(sheet.rgba.size());
        for (std::size_t p = 0; p < sheet.rgba16.size(); ++p) {
            sheet.rgba16[p] = std::uint16_t(fill[p % 4] * 257);
        }
    }
    // Captions: opaque black or white against an opaque background, by its lightness; grey,
    // readable on light and dark pages, over a transparent one.
    std::array<std::uint8_t, 4> ink{128, 128, 128, 255};
    if (fill[3] >= 128) {
        const int light = (299 * fill[0] + 587 * fill[1] + 114 * fill[2]) / 1000;
        ink = light >= 128 ? std::array<std::uint8_t, 4>{0, 0, 0, 255}
                           : std::array<std::uint8_t, 4>{255, 255, 255, 255};
    }
    for (std::size_t i = 0; i < cells.size() && int(i) < l.cells; ++i) {
        const Image &cell = cells[i].image;
        const int column = int(i) % l.columns, row = int(i) / l.columns;
        const int x0 = column * (l.cell_width + l.gap);
        const int y0 = row * (l.cell_height + l.caption + l.gap);
        const int w = std::min(cell.width, l.cell_width), h = std::min(cell.height, l.cell_height);
        for (int y = 0; y < h; ++y) {
            const auto from = std::ptrdiff_t(std::size_t(y) * cell.width * 4);
            const auto to = std::ptrdiff_t((std::size_t(y0 + y) * l.width + std::size_t(x0)) * 4);
            std::copy(cell.rgba.begin() + from, cell.rgba.begin() + from + std::ptrdiff_t(w) * 4,
                      sheet.rgba.begin() + to);
            if (wide) {
                std::copy(cell.rgba16.begin() + from,
                          cell.rgba16.begin() + from + std::ptrdiff_t(w) * 4,
                          sheet.rgba16.begin() + to);
            }
        }
        if (l.caption > 0) {
            const int text_width = int(cells[i].label.size()) * 6 - 1;
            const int tx = x0 + std::max(0, (l.cell_width - text_width) / 2);
            draw_label(sheet, tx, y0 + l.cell_height + 2, x0 + l.cell_width, cells[i].label, ink);
        }
    }
    return sheet;
}

} // namespace dot3
