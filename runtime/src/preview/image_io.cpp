// image_io.cpp - image_io.h on top of OpenImageIO 2.4.
//
// The one file of the preview that speaks C++ to OpenImageIO. Every function
// that C calls catches every exception and turns it into an mtl_error message
// that names the file. Writers go through a temporary file in the destination's
// folder (named with the destination's extension, so that OIIO picks the same
// format) and rename it into place, so a reader never sees half a file and a
// failed write leaves nothing behind.

#include "image_io.h"
#include "oiio_common.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <set>
#include <string>
#include <vector>

namespace {

using mtl_oiio::make_temp;
using mtl_oiio::max_pixels;
using mtl_oiio::oiio_error;

// A font tried when OIIO's default (Droid Sans, which Debian does not ship)
// is not found; fonts-dejavu-core puts it in OIIO's system font search path.
const char fallback_font[] = "DejaVuSans";

// Indices of the three channels to read as RGB, by name (PREFIX R, G, B) when
// the file has them, else the first three non-alpha channels, else grey
// expanded (the one non-alpha channel three times). Empty when there is none.
std::vector<int> pick_channels(const OIIO::ImageSpec &spec, const std::string &prefix)
{
    std::vector<int> named;
    for (const char *c : {"R", "G", "B"}) {
        int index = spec.channelindex(prefix + c);
        if (index >= 0)
            named.push_back(index);
    }
    if (named.size() == 3 || !prefix.empty())
        return named.size() == 3 ? named : std::vector<int>();
    std::vector<int> colour;
    for (int c = 0; c < spec.nchannels && colour.size() < 3; c++) {
        if (c != spec.alpha_channel)
            colour.push_back(c);
    }
    if (colour.size() == 1 || colour.size() == 2)
        return {colour[0], colour[0], colour[0]};
    return colour;
}

// Check the size of an image before allocating for it.
int check_size(const char *path, long long width, long long height, mtl_error *err)
{
    if (width <= 0 || height <= 0)
        return mtl_error_set(err, "image '%s' is empty (%lld x %lld)", path, width, height);
    if (uint64_t(width) * uint64_t(height) > max_pixels)
        return mtl_error_set(err, "image '%s' is too large (%lld x %lld)", path, width, height);
    return 0;
}

// Read the channels `prefix` names (see pick_channels) of `path` into *out.
int read_rgb(const char *path, const std::string &prefix, image_rgb *out, mtl_error *err)
{
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        return mtl_error_set(err, "cannot read image '%s': %s", path, oiio_error().c_str());
    const OIIO::ImageSpec &spec = in->spec();
    if (spec.deep || spec.depth > 1)
        return mtl_error_set(err, "image '%s' is deep or a volume; a flat 2-D image is needed",
                             path);
    if (check_size(path, spec.width, spec.height, err) != 0)
        return -1;
    std::vector<int> rgb = pick_channels(spec, prefix);
    if (rgb.empty())
        return prefix.empty()
                   ? mtl_error_set(err, "image '%s' has no colour channels", path)
                   : mtl_error_set(err, "image '%s' has no layer '%s' (channels %sR, %sG, %sB)",
                                   path, prefix.substr(0, prefix.size() - 1).c_str(),
                                   prefix.c_str(), prefix.c_str(), prefix.c_str());
    size_t count = size_t(spec.width) * size_t(spec.height);
    std::vector<float> all(count * size_t(spec.nchannels));
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        return mtl_error_set(err, "cannot read pixels of '%s': %s", path, in->geterror().c_str());
    float *pixels = static_cast<float *>(std::malloc(count * 3 * sizeof(float)));
    if (!pixels)
        return mtl_error_set(err, "out of memory reading '%s'", path);
    for (size_t i = 0; i < count; i++) {
        for (int c = 0; c < 3; c++)
            pixels[3 * i + c] = all[i * size_t(spec.nchannels) + size_t(rgb[c])];
    }
    out->width = uint32_t(spec.width);
    out->height = uint32_t(spec.height);
    out->pixels = pixels;
    return 0;
}

// Write `pixels` (spec's layout and `type`) to a temporary file, then rename
// it to `path`. On any failure the temporary file is removed.
int write_atomic(const char *path, const OIIO::ImageSpec &spec, OIIO::TypeDesc type,
                 const void *pixels, mtl_error *err)
{
    std::string temp = make_temp(path, err);
    if (temp.empty())
        return -1;
    bool ok = false;
    std::string problem;
    auto out = OIIO::ImageOutput::create(temp);
    if (!out)
        problem = oiio_error();
    else if (!out->open(temp, spec) || !out->write_image(type, pixels) || !out->close())
        problem = out->geterror();
    else if (std::rename(temp.c_str(), path) != 0)
        problem = std::strerror(errno);
    else
        ok = true;
    if (ok)
        return 0;
    out.reset(); // closes the file, if it is still open, before it is removed
    std::remove(temp.c_str());
    return mtl_error_set(err, "cannot write image '%s': %s", path,
                         problem.empty() ? "unknown error" : problem.c_str());
}

// Check the layers of image_write_exr: pixels present, names present, unique
// and not empty.
int check_layers(const char *path, const image_layer *layers, uint32_t count, mtl_error *err)
{
    if (count == 0 || !layers)
        return mtl_error_set(err, "cannot write '%s': no layers given", path);
    std::set<std::string> seen;
    for (uint32_t i = 0; i < count; i++) {
        if (!layers[i].name || !layers[i].name[0] || !layers[i].pixels)
            return mtl_error_set(err, "cannot write '%s': layer %u has no name or no pixels",
                                 path, unsigned(i));
        if (!seen.insert(layers[i].name).second)
            return mtl_error_set(err, "cannot write '%s': layer '%s' appears twice", path,
                                 layers[i].name);
    }
    return 0;
}

// Channel names and interleaved pixels of the layers, beauty first.
void interleave_layers(uint32_t width, uint32_t height, const image_layer *layers,
                       uint32_t count, std::vector<std::string> &names,
                       std::vector<float> &pixels)
{
    std::vector<uint32_t> order;
    for (uint32_t i = 0; i < count; i++) {
        if (std::strcmp(layers[i].name, "beauty") == 0)
            order.insert(order.begin(), i);
        else
            order.push_back(i);
    }
    for (uint32_t i : order) {
        std::string prefix = std::strcmp(layers[i].name, "beauty") == 0
                                 ? std::string()
                                 : std::string(layers[i].name) + ".";
        for (const char *c : {"R", "G", "B"})
            names.push_back(prefix + c);
    }
    size_t count_pixels = size_t(width) * size_t(height), channels = 3 * size_t(count);
    pixels.resize(count_pixels * channels);
    for (size_t slot = 0; slot < order.size(); slot++) {
        const float *src = layers[order[slot]].pixels;
        for (size_t p = 0; p < count_pixels; p++) {
            for (size_t c = 0; c < 3; c++)
                pixels[p * channels + 3 * slot + c] = src[3 * p + c];
        }
    }
}

// A display-encoded value in [0, 1] as 8 bits: clamped, rounded; NaN is 0.
uint8_t encode_8bit(float v)
{
    if (!(v > 0.0f))
        return 0;
    if (v >= 1.0f)
        return 255;
    return uint8_t(std::lround(v * 255.0f));
}

// render_text into `buf` with the default font, then the fallback font.
bool draw_with_some_font(OIIO::ImageBuf &buf, int x, int y, const char *text, int size,
                         const float rgb[3])
{
    OIIO::cspan<float> colour(rgb, 3);
    for (const char *font : {"", fallback_font}) {
        if (OIIO::ImageBufAlgo::render_text(buf, x, y, text, size, font, colour,
                                            OIIO::ImageBufAlgo::TextAlignX::Left,
                                            OIIO::ImageBufAlgo::TextAlignY::Top))
            return true;
        buf.geterror(); // clear it, so that the ImageBuf does not report it
    }
    return false;
}

} // namespace

namespace {

// Read an image as float RGB; see image_io.h.

// Read one layer of an image as float RGB; see image_io.h.
int module_read_layer(const char *path, const char *layer, image_rgb *out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "image_read needs somewhere to put the image");
    *out = image_rgb{0, 0, nullptr};
    if (!path || !path[0])
        return mtl_error_set(err, "image_read got no file name");
    try {
        std::string prefix;
        if (layer && std::strcmp(layer, "beauty") != 0)
            prefix = std::string(layer) + ".";
        return read_rgb(path, prefix, out, err);
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot read image '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot read image '%s': unknown error", path);
    }
}

// The size and channel count of an image, from its header; see image_io.h.
int module_info(const char *path, uint32_t *channels, uint32_t *width, uint32_t *height,
                mtl_error *err)
{
    if (!path || !path[0])
        return mtl_error_set(err, "image_info got no file name");
    try {
        auto in = OIIO::ImageInput::open(path);
        if (!in)
            return mtl_error_set(err, "cannot read image '%s': %s", path, oiio_error().c_str());
        const OIIO::ImageSpec &spec = in->spec();
        if (spec.deep || spec.depth > 1)
            return mtl_error_set(err, "image '%s' is deep or a volume; a flat 2-D image is "
                                 "needed", path);
        if (check_size(path, spec.width, spec.height, err) != 0)
            return -1;
        if (channels)
            *channels = uint32_t(spec.nchannels);
        if (width)
            *width = uint32_t(spec.width);
        if (height)
            *height = uint32_t(spec.height);
        return 0;
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot read image '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot read image '%s': unknown error", path);
    }
}

// Write a multi-layer float EXR atomically; see image_io.h.
int module_write_exr(const char *path, uint32_t width, uint32_t height,
                    const image_layer *layers, uint32_t layer_count, mtl_error *err)
{
    if (!path || !path[0])
        return mtl_error_set(err, "image_write_exr got no file name");
    try {
        if (check_size(path, width, height, err) != 0 ||
            check_layers(path, layers, layer_count, err) != 0)
            return -1;
        std::vector<std::string> names;
        std::vector<float> pixels;
        interleave_layers(width, height, layers, layer_count, names, pixels);
        OIIO::ImageSpec spec(int(width), int(height), int(names.size()), OIIO::TypeDesc::FLOAT);
        spec.channelnames = names;
        spec.attribute("compression", "zip");
        return write_atomic(path, spec, OIIO::TypeDesc::FLOAT, pixels.data(), err);
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot write image '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot write image '%s': unknown error", path);
    }
}

// Write display-encoded RGB as 8 bits a channel, atomically; see image_io.h.
int module_write_display(const char *path, uint32_t width, uint32_t height, const float *rgb,
                        mtl_error *err)
{
    if (!path || !path[0])
        return mtl_error_set(err, "image_write_display got no file name");
    if (!rgb)
        return mtl_error_set(err, "cannot write '%s': no pixels given", path);
    try {
        if (check_size(path, width, height, err) != 0)
            return -1;
        size_t count = size_t(width) * size_t(height) * 3;
        std::vector<uint8_t> bytes(count);
        for (size_t i = 0; i < count; i++)
            bytes[i] = encode_8bit(rgb[i]);
        OIIO::ImageSpec spec(int(width), int(height), 3, OIIO::TypeDesc::UINT8);
        spec.attribute("oiio:ColorSpace", "sRGB");
        return write_atomic(path, spec, OIIO::TypeDesc::UINT8, bytes.data(), err);
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot write image '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot write image '%s': unknown error", path);
    }
}

// Draw a label into a float RGB image in place; see image_io.h.
int module_draw_text(float *pixels, uint32_t width, uint32_t height, int x, int y,
                    const char *text, int size, const float rgb[3])
{
    if (!pixels || !text || !rgb || size <= 0 || width == 0 || height == 0 ||
        uint64_t(width) * height > max_pixels)
        return -1;
    try {
        OIIO::ImageSpec spec(int(width), int(height), 3, OIIO::TypeDesc::FLOAT);
        OIIO::ImageBuf buf(spec, pixels);
        bool drawn = draw_with_some_font(buf, x, y, text, size, rgb);
        OIIO::geterror(); // drop any global error text a missing font left
        return drawn ? 0 : -1;
    } catch (...) {
        return -1;
    }
}

// Free the pixels of an image read by image_read and zero the record.
void module_free(image_rgb *img)
{
    if (!img)
        return;
    std::free(img->pixels);
    *img = image_rgb{0, 0, nullptr};
}

} // namespace

// The module's one exported symbol: the table the runtime's loader
// (image_io_loader.c) finds with dlsym, so that only programs that read or
// write images pay for loading OpenImageIO and its many dependencies.
extern "C" __attribute__((visibility("default"))) const image_io_api *mtl_image_io_api(void)
{
    static const image_io_api api = {
        MTL_IMAGE_IO_API_VERSION, module_read_layer, module_write_exr, module_write_display,
        module_draw_text, module_free, module_info,
    };
    return &api;
}
