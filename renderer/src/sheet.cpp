// Several-cell renders (dot3/sheet.hpp): the cells of views and turntables as single renders
// sharing one prepared geometry, frames cut from the frame sheet, and the answer encoded as a
// sheet or an animation.

#include "dot3/sheet.hpp"

#include "prepare/prepare.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace dot3 {

namespace {

using Clock = std::chrono::steady_clock;

std::string upper(std::string_view s) {
    std::string out(s);
    for (char &c : out) {
        c = c >= 'a' && c <= 'z' ? char(c - 'a' + 'A') : c;
    }
    return out;
}

// Degrees as a caption says them: 0 <= d < 360, at most one decimal.
std::string degrees_label(double d) {
    d = std::fmod(d, 360.0);
    d = d < 0 ? d + 360 : d;
    const double tenths = std::round(d * 10) / 10;
    std::ostringstream s;
    s << (tenths >= 360 ? 0.0 : tenths);
    return "YAW " + s.str();
}

Vec3f turned(const Vec3f &v, float degrees) {
    // About +Y, right-handed (+Z towards +X for a positive angle), as the orbit's yaw turns.
    const double a = double(degrees) * 3.14159265358979323846 / 180;
    const double c = std::cos(a), s = std::sin(a);
    return {float(c * v[0] + s * v[2]), v[1], float(-s * v[0] + c * v[2])};
}

void add_stats(RenderStats &total, const RenderStats &cell) {
    total.prepare_ms += cell.prepare_ms;
    total.upload_ms += cell.upload_ms;
    total.draw_ms += cell.draw_ms;
    total.pose_ms += cell.pose_ms;
    total.recompute_ms += cell.recompute_ms;
    total.triangles = std::max(total.triangles, cell.triangles);
    total.fallback_vertices = std::max(total.fallback_vertices, cell.fallback_vertices);
    for (const std::string &note : cell.notes) {
        if (std::find(total.notes.begin(), total.notes.end(), note) == total.notes.end()) {
            total.notes.push_back(note);
        }
    }
}

// The options of one single render: what makes a sheet taken out.
RenderOptions single_options(const RenderOptions &o) {
    RenderOptions single = o;
    single.views.clear();
    single.turntable = 0;
    single.frames = 0;
    single.columns = 0;
    single.gap = -1;
    single.labels = -1;
    single.animated = false;
    return single;
}

// The turntable's frame `i` of `n`: the camera turned by 360 i / n about +Y from the request's
// yaw, and the lights either turned with it or kept where the first frame has them.
RenderOptions turntable_frame(const Scene &scene, const RenderOptions &o, int i, int n) {
    RenderOptions single = single_options(o);
    Camera first = o.camera;
    if (o.view_preset) {
        first.yaw = kViewPresetAngles[std::size_t(*o.view_preset)][0];
        first.pitch = kViewPresetAngles[std::size_t(*o.view_preset)][1];
    }
    const float step = 360.0f * float(i) / float(n);
    single.view_preset.reset();
    single.camera = first;
    single.camera.yaw = first.yaw + step;
    if (o.light_follows == RenderOptions::LightFollows::camera) {
        // The key light is the camera's already; given or asset lights and the environment turn.
        if (!o.lights_given && !scene.lights.empty()) {
            single.lights = scene.lights;
            single.lights_given = true;
        }
        if (single.lights_given) {
            for (Light &l : single.lights) {
                l.direction = turned(l.direction, step);
                l.position = turned(l.position, step);
            }
        }
        single.environment_rotation = o.environment_rotation + step;
    } else if (detail::uses_key_light(scene, o)) {
        single.lights = {detail::orbit_key_light(first, o.shading)};
        single.lights_given = true;
    }
    return single;
}

} // namespace

Result<std::vector<SheetCell>> render_cells(RenderContext &context, const Scene &scene,
                                            const RenderOptions &o, RenderStats *stats,
                                            const PreparedGeometry *geometry) {
    auto layout = sheet_layout(o);
    if (!layout) {
        return layout.error();
    }
    RenderStats total;
    std::vector<SheetCell> cells;
    const auto one = [&](const RenderOptions &single, std::string label) -> Status {
        RenderStats st;
        auto image = render(context, scene, single, &st, geometry);
        if (!image) {
            return image.error();
        }
        add_stats(total, st);
        total.frames = cells.size() + 1;
        cells.push_back({std::move(image.value()), std::move(label)});
        return Ok{};
    };
    switch (layout->kind) {
    case SheetKind::none:
        if (auto s = one(o, ""); !s) {
            return s.error();
        }
        break;
    case SheetKind::frames: {
        // One draw of every frame (one camera for the animation), cut into its cells.
        RenderOptions whole = single_options(o);
        whole.frames = o.frames;
        // An animation's frames are drawn in the default columns (at most 4096 pixels a side).
        whole.columns = layout->animated ? 0 : layout->columns;
        RenderStats st;
        auto sheet = render(context, scene, whole, &st, geometry);
        if (!sheet) {
            return sheet.error();
        }
        add_stats(total, st);
        total.frames = st.frames;
        for (int i = 0; i < layout->cells; ++i) {
            SheetCell cell;
            cell.image.width = o.width;
            cell.image.height = o.height;
            cell.image.rgba.resize(std::size_t(o.width) * std::size_t(o.height) * 4);
            // A 16-bit read-back (raw views at bit_depth 16) is cut into cells as well.
            const bool wide = sheet->rgba16.size() == sheet->rgba.size();
            if (wide) {
                cell.image.rgba16.resize(cell.image.rgba.size());
            }
            const int columns = std::max(1, sheet->width / o.width);
            const int x0 = (i % columns) * o.width, y0 = (i / columns) * o.height;
            for (int y = 0; y < o.height; ++y) {
                const auto from = std::ptrdiff_t(
                    (std::size_t(y0 + y) * std::size_t(sheet->width) + std::size_t(x0)) * 4);
                const auto to = std::ptrdiff_t(std::size_t(y) * o.width * 4);
                const auto n = std::ptrdiff_t(o.width) * 4;
                std::copy(sheet->rgba.begin() + from, sheet->rgba.begin() + from + n,
                          cell.image.rgba.begin() + to);
                if (wide) {
                    std::copy(sheet->rgba16.begin() + from, sheet->rgba16.begin() + from + n,
                              cell.image.rgba16.begin() + to);
                }
            }
            cell.label = std::to_string(i + 1) + "/" + std::to_string(layout->cells);
            cells.push_back(std::move(cell));
        }
        break;
    }
    case SheetKind::views:
        for (ViewPreset v : o.views) {
            RenderOptions single = single_options(o);
            single.view_preset = v;
            if (auto s = one(single, upper(kViewPresetNames[std::size_t(v)])); !s) {
                return s.error();
            }
        }
        break;
    case SheetKind::turntable:
        for (int i = 0; i < o.turntable; ++i) {
            const RenderOptions single = turntable_frame(scene, o, i, o.turntable);
            if (auto s = one(single, degrees_label(double(single.camera.yaw))); !s) {
                return s.error();
            }
        }
        break;
    }
    if (stats) {
        add_stats(*stats, total);
        stats->frames = total.frames;
    }
    return cells;
}

Result<std::vector<std::uint8_t>> render_answer(RenderContext &context, const Scene &scene,
                                                const RenderOptions &o,
                                                const EncodeOptions &encoding, RenderStats *stats,
                                                const PreparedGeometry *geometry,
                                                double *encode_ms) {
    auto layout = sheet_layout(o);
    if (!layout) {
        return layout.error();
    }
    if (layout->animated && encoding.format == ImageFormat::jpeg) {
        return Error{ErrorCode::invalid_argument,
                     "animated: jpeg cannot hold an animation (format webp or png)"};
    }
    if (layout->animated && encoding.bit_depth != 8) {
        return Error{ErrorCode::invalid_argument, "animated: bit_depth must be 8"};
    }
    // The whole request's memory and work, before any cell is drawn (render() checks each).
    if (auto s = check_render_budget(scene, o, geometry); !s) {
        return s.error();
    }
    Image image;
    std::vector<Image> frames;
    if (layout->single_pass()) {
        auto whole = render(context, scene, o, stats, geometry);
        if (!whole) {
            return whole.error();
        }
        image = std::move(whole.value());
    } else {
        auto cells = render_cells(context, scene, o, stats, geometry);
        if (!cells) {
            return cells.error();
        }
        if (layout->animated) {
            for (SheetCell &c : *cells) {
                frames.push_back(std::move(c.image));
            }
        } else {
            image = compose_sheet(*cells, *layout, o);
        }
    }
    if (auto s = o.budget.check_deadline("encoding"); !s) {
        return s.error();
    }
    const auto t0 = Clock::now();
    auto encoded = layout->animated ? encode_animation(frames, encoding, o.fps)
                                    : encode_image(image, encoding);
    if (encode_ms) {
        *encode_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    }
    return encoded;
}

} // namespace dot3
