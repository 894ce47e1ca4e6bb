#include "exr_writer.hpp"

#include <ImfChannelList.h>
#include <ImfDeepFrameBuffer.h>
#include <ImfDeepScanLineOutputFile.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStdIO.h>
#include <ImfTiledOutputFile.h>
#include <half.h>

#include <map>
#include <stdexcept>

namespace dot3::test {

namespace {

Imf::Compression compression_of(const std::string &name) {
    static const std::map<std::string, Imf::Compression> kNames = {
        {"none", Imf::NO_COMPRESSION},   {"rle", Imf::RLE_COMPRESSION},
        {"zips", Imf::ZIPS_COMPRESSION}, {"zip", Imf::ZIP_COMPRESSION},
        {"piz", Imf::PIZ_COMPRESSION},   {"pxr24", Imf::PXR24_COMPRESSION},
        {"b44", Imf::B44_COMPRESSION},   {"b44a", Imf::B44A_COMPRESSION},
        {"dwaa", Imf::DWAA_COMPRESSION}, {"dwab", Imf::DWAB_COMPRESSION}};
    return kNames.at(name);
}

std::vector<std::uint8_t> bytes_of(const Imf::StdOSStream &stream) {
    const std::string s = stream.str();
    return {s.begin(), s.end()};
}

Imf::Header header_of(int width, int height, int x0, int y0) {
    Imf::Header header(width, height);
    header.dataWindow() = Imath::Box2i({x0, y0}, {x0 + width - 1, y0 + height - 1});
    header.displayWindow() = header.dataWindow();
    return header;
}

} // namespace

std::vector<std::uint8_t> write_exr(int width, int height, const std::vector<float> &rgb,
                                    const ExrLayout &layout, int x0, int y0) {
    if (rgb.size() != std::size_t(width) * std::size_t(height) * 3) {
        throw std::invalid_argument("write_exr: rgb holds width * height * 3 floats");
    }
    const std::size_t n = std::size_t(width) * std::size_t(height);
    const Imf::PixelType type = layout.half ? Imf::HALF : Imf::FLOAT;
    Imf::Header header = header_of(width, height, x0, y0);
    header.compression() = compression_of(layout.compression);
    std::vector<std::string> names = {"R", "G", "B"};
    if (layout.alpha) {
        names.push_back("A");
    }
    // One plane a channel, of the written type.
    std::vector<std::vector<half>> halves(names.size(), std::vector<half>(n));
    std::vector<std::vector<float>> floats(names.size(), std::vector<float>(n));
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t c = 0; c < names.size(); ++c) {
            const float v = c < 3 ? rgb[i * 3 + c] : 0.5f;
            halves[c][i] = half(v);
            floats[c][i] = v;
        }
    }
    Imf::FrameBuffer frame;
    const Imath::Box2i window = header.dataWindow();
    for (std::size_t c = 0; c < names.size(); ++c) {
        header.channels().insert(names[c], Imf::Channel(type));
        const void *base = layout.half ? static_cast<const void *>(halves[c].data())
                                       : static_cast<const void *>(floats[c].data());
        const std::size_t size = layout.half ? sizeof(half) : sizeof(float);
        frame.insert(names[c],
                     Imf::Slice::Make(type, base, window, size, size * std::size_t(width)));
    }
    std::vector<float> zeros(n, 0.0f);
    for (const std::string &name : layout.extra) {
        header.channels().insert(name, Imf::Channel(Imf::FLOAT));
        frame.insert(name, Imf::Slice::Make(Imf::FLOAT, zeros.data(), window, sizeof(float),
                                            sizeof(float) * std::size_t(width)));
    }
    Imf::StdOSStream stream;
    // Each file writes its offset table as it closes, so the stream is read after.
    if (layout.tiled) {
        header.setTileDescription(Imf::TileDescription(16, 16, Imf::ONE_LEVEL));
        Imf::TiledOutputFile file(stream, header, 0);
        file.setFrameBuffer(frame);
        file.writeTiles(0, file.numXTiles() - 1, 0, file.numYTiles() - 1);
    } else {
        Imf::OutputFile file(stream, header, 0);
        file.setFrameBuffer(frame);
        file.writePixels(height);
    }
    return bytes_of(stream);
}

std::vector<std::uint8_t> write_luminance_exr(int width, int height) {
    Imf::Header header = header_of(width, height, 0, 0);
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    std::vector<float> ones(std::size_t(width) * std::size_t(height), 1.0f);
    Imf::FrameBuffer frame;
    frame.insert("Y", Imf::Slice::Make(Imf::FLOAT, ones.data(), header.dataWindow(), sizeof(float),
                                       sizeof(float) * std::size_t(width)));
    Imf::StdOSStream stream;
    {
        Imf::OutputFile file(stream, header, 0);
        file.setFrameBuffer(frame);
        file.writePixels(height);
    }
    return bytes_of(stream);
}

std::vector<std::uint8_t> write_two_part_exr() {
    std::vector<float> ones(8 * 4, 1.0f);
    Imf::Header headers[2] = {header_of(8, 4, 0, 0), header_of(8, 4, 0, 0)};
    Imf::FrameBuffer frame;
    for (int p = 0; p < 2; ++p) {
        headers[p].setName(p == 0 ? "left" : "right");
        headers[p].setType(Imf::SCANLINEIMAGE);
        for (const char *c : {"R", "G", "B"}) {
            headers[p].channels().insert(c, Imf::Channel(Imf::FLOAT));
        }
    }
    for (const char *c : {"R", "G", "B"}) {
        frame.insert(c, Imf::Slice::Make(Imf::FLOAT, ones.data(), headers[0].dataWindow(),
                                         sizeof(float), sizeof(float) * 8));
    }
    Imf::StdOSStream stream;
    {
        Imf::MultiPartOutputFile file(stream, headers, 2, false, 0);
        for (int p = 0; p < 2; ++p) {
            Imf::OutputPart part(file, p);
            part.setFrameBuffer(frame);
            part.writePixels(4);
        }
    }
    return bytes_of(stream);
}

std::vector<std::uint8_t> write_deep_exr() {
    Imf::Header header = header_of(8, 4, 0, 0);
    header.setType(Imf::DEEPSCANLINE);
    header.compression() = Imf::ZIPS_COMPRESSION;
    header.channels().insert("R", Imf::Channel(Imf::FLOAT));
    std::vector<unsigned> counts(8 * 4, 1);
    std::vector<float> samples(8 * 4, 1.0f);
    std::vector<float *> pointers(8 * 4);
    for (std::size_t i = 0; i < pointers.size(); ++i) {
        pointers[i] = &samples[i];
    }
    Imf::DeepFrameBuffer frame;
    frame.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char *>(counts.data()),
                                            sizeof(unsigned), sizeof(unsigned) * 8));
    frame.insert("R", Imf::DeepSlice(Imf::FLOAT, reinterpret_cast<char *>(pointers.data()),
                                     sizeof(float *), sizeof(float *) * 8, sizeof(float)));
    Imf::StdOSStream stream;
    {
        Imf::DeepScanLineOutputFile file(stream, header, 0);
        file.setFrameBuffer(frame);
        file.writePixels(4);
    }
    return bytes_of(stream);
}

std::vector<std::uint8_t> two_tone_exr(int width, const float top[3], const float bottom[3]) {
    const int height = width / 2;
    std::vector<float> rgb;
    rgb.reserve(std::size_t(width) * std::size_t(height) * 3);
    for (int y = 0; y < height; ++y) {
        const float *c = y < height / 2 ? top : bottom;
        for (int x = 0; x < width; ++x) {
            rgb.insert(rgb.end(), c, c + 3);
        }
    }
    return write_exr(width, height, rgb);
}

} // namespace dot3::test
