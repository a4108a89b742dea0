// texture_io.cpp - texture_io.h on top of OpenImageIO 2.4: N-channel float
// images, tiled MIP textures (make_texture) and a TextureSystem.
//
// Lives in the OpenImageIO module (libmtl_image.so) beside image_io.cpp. Every
// function C calls catches every exception and turns it into an mtl_error
// message naming the file. Writers go through a temporary file in the
// destination's folder (with the destination's extension, so that OIIO picks
// the same format) and rename it into place.

#include "texture_io.h"
#include "preview/oiio_common.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace {

using mtl_oiio::make_temp;
using mtl_oiio::max_pixels;
using mtl_oiio::oiio_error;

// Tile size of the MIP textures written (OIIO's and maketx's default).
const int mip_tile = 64;

int check_image(const char *path, const texture_image *img, mtl_error *err)
{
    if (!path || !path[0])
        return mtl_error_set(err, "texture write got no file name");
    if (!img || !img->pixels)
        return mtl_error_set(err, "cannot write '%s': no pixels given", path);
    if (img->width == 0 || img->height == 0 ||
        uint64_t(img->width) * img->height > max_pixels)
        return mtl_error_set(err, "cannot write '%s': bad size %u x %u", path,
                             unsigned(img->width), unsigned(img->height));
    if (img->channels < 1 || img->channels > TEXTURE_IO_MAX_CHANNELS)
        return mtl_error_set(err, "cannot write '%s': %u channels (1 to %d allowed)", path,
                             unsigned(img->channels), TEXTURE_IO_MAX_CHANNELS);
    return 0;
}

// Rename `temp` to `path`, or remove it; 0 or -1 with a message.
int finish_temp(const std::string &temp, const char *path, bool written,
                const std::string &problem, mtl_error *err)
{
    if (written && std::rename(temp.c_str(), path) == 0)
        return 0;
    std::string why = written ? std::string(std::strerror(errno)) : problem;
    std::remove(temp.c_str());
    return mtl_error_set(err, "cannot write texture '%s': %s", path,
                         why.empty() ? "unknown error" : why.c_str());
}

// The spec of `img` with channel names (given, or R G B A c4 c5 ...).
OIIO::ImageSpec image_spec(const texture_image *img, OIIO::TypeDesc type,
                           const char *const *names)
{
    OIIO::ImageSpec spec(int(img->width), int(img->height), int(img->channels), type);
    for (uint32_t c = 0; c < img->channels; c++) {
        if (names && names[c])
            spec.channelnames[c] = names[c];
    }
    if (!names && img->channels == 2)
        spec.channelnames = {"Y", "A"};
    if (!names && img->channels == 1)
        spec.channelnames = {"Y"};
    return spec;
}

int read_image(const char *path, texture_image *out, mtl_error *err)
{
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        return mtl_error_set(err, "cannot read texture '%s': %s", path, oiio_error().c_str());
    const OIIO::ImageSpec &spec = in->spec();
    if (spec.deep || spec.depth > 1)
        return mtl_error_set(err, "texture '%s' is deep or a volume; a flat 2-D image is needed",
                             path);
    if (spec.width <= 0 || spec.height <= 0 ||
        uint64_t(spec.width) * uint64_t(spec.height) > max_pixels)
        return mtl_error_set(err, "texture '%s' has a bad size (%d x %d)", path, spec.width,
                             spec.height);
    if (spec.nchannels < 1 || spec.nchannels > TEXTURE_IO_MAX_CHANNELS)
        return mtl_error_set(err, "texture '%s' has %d channels (1 to %d allowed)", path,
                             spec.nchannels, TEXTURE_IO_MAX_CHANNELS);
    size_t count = size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels);
    float *pixels = static_cast<float *>(std::malloc(count * sizeof(float)));
    if (!pixels)
        return mtl_error_set(err, "out of memory reading '%s'", path);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels)) {
        std::free(pixels);
        return mtl_error_set(err, "cannot read pixels of '%s': %s", path,
                             in->geterror().c_str());
    }
    out->width = uint32_t(spec.width);
    out->height = uint32_t(spec.height);
    out->channels = uint32_t(spec.nchannels);
    out->pixels = pixels;
    return 0;
}

// ------------------------------------------------------------- table --

int module_read(const char *path, texture_image *out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "texture read needs somewhere to put the image");
    *out = texture_image{0, 0, 0, nullptr};
    if (!path || !path[0])
        return mtl_error_set(err, "texture read got no file name");
    try {
        return read_image(path, out, err);
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot read texture '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot read texture '%s': unknown error", path);
    }
}

int module_is_mip(const char *path)
{
    if (!path || !path[0])
        return 0;
    try {
        auto in = OIIO::ImageInput::open(path);
        if (!in) {
            OIIO::geterror();
            return 0;
        }
        bool tiled = in->spec().tile_width > 0;
        OIIO::ImageSpec level1;
        bool mip = in->seek_subimage(0, 1, level1);
        return tiled && mip ? 1 : 0;
    } catch (...) {
        return 0;
    }
}

int module_write(const char *path, const texture_image *img, texture_bits bits,
                 const char *const *names, mtl_error *err)
{
    if (check_image(path, img, err) != 0)
        return -1;
    try {
        OIIO::TypeDesc type = bits == TEXTURE_BITS_8    ? OIIO::TypeDesc::UINT8
                              : bits == TEXTURE_BITS_16 ? OIIO::TypeDesc::UINT16
                                                        : OIIO::TypeDesc::FLOAT;
        OIIO::ImageSpec spec = image_spec(img, type, names);
        spec.attribute("compression", "zip");
        std::string temp = make_temp(path, err);
        if (temp.empty())
            return -1;
        std::string problem;
        bool written = false;
        {
            auto out = OIIO::ImageOutput::create(temp);
            if (!out)
                problem = oiio_error();
            else if (!out->open(temp, spec) ||
                     !out->write_image(OIIO::TypeDesc::FLOAT, img->pixels) || !out->close())
                problem = out->geterror();
            else
                written = true;
        }
        return finish_temp(temp, path, written, problem, err);
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot write texture '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot write texture '%s': unknown error", path);
    }
}

int module_write_mip(const char *path, const texture_image *img, const char *const *names,
                     mtl_error *err)
{
    if (check_image(path, img, err) != 0)
        return -1;
    try {
        OIIO::ImageSpec spec = image_spec(img, OIIO::TypeDesc::FLOAT, names);
        // The buffer wraps the caller's pixels; make_texture only reads them.
        OIIO::ImageBuf buf(spec, img->pixels);
        OIIO::ImageSpec config;
        config.format = OIIO::TypeDesc::FLOAT;
        config.tile_width = config.tile_height = mip_tile;
        config.tile_depth = 1;
        config.attribute("compression", "zip");
        config.attribute("wrapmodes", "periodic,periodic");
        // Box reduction: each coarser texel is the plain mean of the texels it
        // covers, so moments and colours average linearly down the pyramid.
        config.attribute("maketx:filtername", "box");
        config.attribute("maketx:highlightcomp", 0);
        config.attribute("maketx:fixnan", "none");
        std::string temp = make_temp(path, err);
        if (temp.empty())
            return -1;
        bool written = OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, buf,
                                                        temp, config);
        std::string problem = written ? std::string() : oiio_error();
        return finish_temp(temp, path, written, problem, err);
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot write texture '%s': %s", path, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot write texture '%s': unknown error", path);
    }
}

void module_free_image(texture_image *img)
{
    if (!img)
        return;
    std::free(img->pixels);
    *img = texture_image{0, 0, 0, nullptr};
}

void *module_ts_create(mtl_error *err)
{
    try {
        OIIO::TextureSystem *ts = OIIO::TextureSystem::create(false);
        if (!ts) {
            mtl_error_set(err, "cannot create an OpenImageIO texture system: %s",
                          oiio_error().c_str());
            return nullptr;
        }
        // Files that are not MIP-mapped are still read (level 0 only), and
        // no automatic MIP generation hides a missing texture build step.
        ts->attribute("automip", 0);
        return ts;
    } catch (const std::exception &e) {
        mtl_error_set(err, "cannot create an OpenImageIO texture system: %s", e.what());
    } catch (...) {
        mtl_error_set(err, "cannot create an OpenImageIO texture system: unknown error");
    }
    return nullptr;
}

void module_ts_destroy(void *ts)
{
    if (!ts)
        return;
    try {
        OIIO::TextureSystem::destroy(static_cast<OIIO::TextureSystem *>(ts), true);
    } catch (...) {
        // Nothing to recover in a destructor.
    }
}

void *ts_open(OIIO::TextureSystem *ts, const char *path, int *channels, uint32_t *width,
              uint32_t *height, mtl_error *err)
{
    OIIO::ustring name(path);
    OIIO::TextureSystem::TextureHandle *h = ts->get_texture_handle(name);
    int n = 0, res[2] = {0, 0};
    if (!h || !ts->good(h) || !ts->get_texture_info(h, nullptr, 0, OIIO::ustring("channels"),
                                                    OIIO::TypeDesc::INT, &n) ||
        !ts->get_texture_info(h, nullptr, 0, OIIO::ustring("resolution"),
                              OIIO::TypeDesc(OIIO::TypeDesc::INT, 2), res)) {
        std::string why = ts->geterror();
        mtl_error_set(err, "cannot open texture '%s': %s", path,
                      why.empty() ? "unreadable" : why.c_str());
        return nullptr;
    }
    if (n < 1 || n > TEXTURE_IO_MAX_CHANNELS) {
        mtl_error_set(err, "texture '%s' has %d channels (1 to %d allowed)", path, n,
                      TEXTURE_IO_MAX_CHANNELS);
        return nullptr;
    }
    ts->close(name); // keep the header, drop the open file (see texture_io.h)
    *channels = n;
    *width = uint32_t(res[0]);
    *height = uint32_t(res[1]);
    return h;
}

void *module_ts_open(void *ts, const char *path, int *channels, uint32_t *width,
                     uint32_t *height, mtl_error *err)
{
    if (!ts || !path || !path[0] || !channels || !width || !height) {
        mtl_error_set(err, "texture open needs a texture system, a file name and outputs");
        return nullptr;
    }
    try {
        return ts_open(static_cast<OIIO::TextureSystem *>(ts), path, channels, width, height,
                       err);
    } catch (const std::exception &e) {
        mtl_error_set(err, "cannot open texture '%s': %s", path, e.what());
    } catch (...) {
        mtl_error_set(err, "cannot open texture '%s': unknown error", path);
    }
    return nullptr;
}

int module_ts_lookup(void *ts_, void *handle, const texture_io_coords *c, int first, int count,
                     float *out, char *msg, size_t cap)
{
    try {
        OIIO::TextureSystem *ts = static_cast<OIIO::TextureSystem *>(ts_);
        OIIO::TextureOpt opt;
        opt.firstchannel = first;
        opt.swrap = opt.twrap = OIIO::TextureOpt::WrapPeriodic;
        opt.interpmode = OIIO::TextureOpt::InterpBilinear;
        opt.mipmode = OIIO::TextureOpt::MipModeAniso;
        auto *h = static_cast<OIIO::TextureSystem::TextureHandle *>(handle);
        if (ts->texture(h, nullptr, opt, c->s, c->t, c->dsdx, c->dtdx, c->dsdy, c->dtdy, count,
                        out))
            return 0;
        std::string why = ts->geterror(); // also clears this thread's pending error
        if (msg && cap) // OIIO's first line says what happened; the rest repeats it
            std::snprintf(msg, cap, "%s",
                          why.empty() ? "lookup failed" : why.substr(0, why.find('\n')).c_str());
    } catch (const std::exception &e) {
        if (msg && cap)
            std::snprintf(msg, cap, "%s", e.what());
    } catch (...) {
        if (msg && cap)
            std::snprintf(msg, cap, "unknown error");
    }
    return -1;
}

} // namespace

// The module's texture table, found with dlsym by texture_io_get
// (preview/image_io_loader.c).
extern "C" __attribute__((visibility("default"))) const texture_io_api *mtl_texture_io_api(void)
{
    static const texture_io_api api = {
        MTL_TEXTURE_IO_API_VERSION, module_read,      module_is_mip,
        module_write,               module_write_mip, module_free_image,
        module_ts_create,           module_ts_destroy, module_ts_open,
        module_ts_lookup,
    };
    return &api;
}
