// ocio_shim.cpp - mtl/color.h on top of OpenColorIO 2.1.
//
// The one file that speaks C++ to OpenColorIO. Every function that C calls
// catches every exception and turns it into an mtl_error message.

#include "mtl/color.h"

#include <OpenColorIO/OpenColorIO.h>

#include <cstdlib>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <unistd.h>

namespace OCIO = OCIO_NAMESPACE;

namespace {

const char working_space[] = "lin_rec709";

// Pixels per apply() call, so that each image description stays well inside
// the range of OCIO's `long` dimensions.
const size_t pixels_per_apply = size_t(1) << 20;

std::string installed_config()
{
    return std::string(MTL_DATA_DIR) + "/config.ocio";
}

std::string source_tree_config()
{
    return std::string(MTL_SOURCE_DIR) + "/runtime/config.ocio";
}

// The file to load when the caller names none (see mtl_color_config_create).
std::string default_config_path()
{
    const char *env = std::getenv("OCIO");
    if (env && *env)
        return env;
    std::string installed = installed_config();
    if (access(installed.c_str(), R_OK) == 0)
        return installed;
    return source_tree_config();
}

// "a b c" from the config's colour spaces, for messages.
std::string space_list(const OCIO::ConstConfigRcPtr &config)
{
    std::string list;
    for (int i = 0; i < config->getNumColorSpaces(); i++) {
        if (!list.empty())
            list += ' ';
        list += config->getColorSpaceNameByIndex(i);
    }
    return list;
}

bool has_display(const OCIO::ConstConfigRcPtr &config, const std::string &display)
{
    for (int i = 0; i < config->getNumDisplays(); i++) {
        if (display == config->getDisplay(i))
            return true;
    }
    return false;
}

std::string display_list(const OCIO::ConstConfigRcPtr &config)
{
    std::string list;
    for (int i = 0; i < config->getNumDisplays(); i++)
        list += (list.empty() ? "" : " ") + std::string(config->getDisplay(i));
    return list;
}

std::string view_list(const OCIO::ConstConfigRcPtr &config, const char *display)
{
    std::string list;
    for (int i = 0; i < config->getNumViews(display); i++)
        list += (list.empty() ? "" : " ") + std::string(config->getView(display, i));
    return list;
}

bool has_view(const OCIO::ConstConfigRcPtr &config, const char *display, const std::string &view)
{
    for (int i = 0; i < config->getNumViews(display); i++) {
        if (view == config->getView(display, i))
            return true;
    }
    return false;
}

void apply(const OCIO::ConstCPUProcessorRcPtr &cpu, float *rgb, size_t pixel_count)
{
    for (size_t done = 0; done < pixel_count; done += pixels_per_apply) {
        size_t n = pixel_count - done < pixels_per_apply ? pixel_count - done : pixels_per_apply;
        OCIO::PackedImageDesc image(rgb + 3 * done, long(n), 1, 3);
        cpu->apply(image);
    }
}

} // namespace

struct mtl_color_config {
    OCIO::ConstConfigRcPtr config;
    std::string path;
    // Processors by conversion: "s\x1f" from "\x1f" to for colour spaces,
    // "d\x1f" display "\x1f" view for displays.
    mutable std::mutex lock;
    mutable std::map<std::string, OCIO::ConstCPUProcessorRcPtr> processors;

    // The cached processor for `key`, made by `make` on first use. `make`
    // runs outside the lock; when two threads race, the first stored wins.
    template <typename Make>
    OCIO::ConstCPUProcessorRcPtr processor(const std::string &key, Make make) const
    {
        {
            std::lock_guard<std::mutex> hold(lock);
            auto found = processors.find(key);
            if (found != processors.end())
                return found->second;
        }
        OCIO::ConstCPUProcessorRcPtr made = make();
        std::lock_guard<std::mutex> hold(lock);
        return processors.emplace(key, made).first->second;
    }
};

extern "C" {

// Load, validate and wrap a configuration; see mtl/color.h.
int mtl_color_config_create(const char *path, mtl_color_config **out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "mtl_color_config_create needs somewhere to put the config");
    *out = nullptr;
    std::string file;
    try {
        file = path ? std::string(path) : default_config_path();
        OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(file.c_str());
        config->validate();
        mtl_color_config *made = new mtl_color_config;
        made->config = config;
        made->path = file;
        *out = made;
        return 0;
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot load colour config '%s': %s", file.c_str(), e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot load colour config '%s': unknown error", file.c_str());
    }
}

// Free the config and NULL the caller's pointer.
void mtl_color_config_destroy(mtl_color_config **c)
{
    if (!c || !*c)
        return;
    try {
        delete *c;
    } catch (...) {
        // A destructor that throws leaves nothing to recover; the pointer is cleared anyway.
    }
    *c = nullptr;
}

// The file the config came from.
const char *mtl_color_config_path(const mtl_color_config *c)
{
    return c ? c->path.c_str() : "";
}

// Convert RGB triples between two colour spaces of the config, in place.
int mtl_color_convert(const mtl_color_config *c, const char *from_space, const char *to_space,
                      float *rgb, size_t pixel_count, mtl_error *err)
{
    if (!c || !from_space || !to_space)
        return mtl_error_set(err, "colour conversion needs a config and two colour space names");
    if (pixel_count > 0 && !rgb)
        return mtl_error_set(err, "colour conversion of %zu pixels got no pixels", pixel_count);
    try {
        for (const char *space : {from_space, to_space}) {
            if (!c->config->getColorSpace(space))
                return mtl_error_set(err, "unknown colour space '%s' in '%s'; it has: %s", space,
                                     c->path.c_str(), space_list(c->config).c_str());
        }
        std::string key = std::string("s\x1f") + from_space + "\x1f" + to_space;
        auto cpu = c->processor(key, [&] {
            return c->config->getProcessor(from_space, to_space)->getDefaultCPUProcessor();
        });
        apply(cpu, rgb, pixel_count);
        return 0;
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot convert colours from '%s' to '%s': %s", from_space,
                             to_space, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot convert colours from '%s' to '%s': unknown error",
                             from_space, to_space);
    }
}

// Convert working-space RGB triples to a display's encoded values, in place.
int mtl_color_to_display(const mtl_color_config *c, const char *display, const char *view,
                         float *rgb, size_t pixel_count, mtl_error *err)
{
    if (!c || !display || !view)
        return mtl_error_set(err, "display conversion needs a config, a display and a view");
    if (pixel_count > 0 && !rgb)
        return mtl_error_set(err, "display conversion of %zu pixels got no pixels", pixel_count);
    try {
        if (!has_display(c->config, display))
            return mtl_error_set(err, "unknown display '%s' in '%s'; it has: %s", display,
                                 c->path.c_str(), display_list(c->config).c_str());
        if (!has_view(c->config, display, view))
            return mtl_error_set(err, "display '%s' has no view '%s'; it has: %s", display, view,
                                 view_list(c->config, display).c_str());
        if (!c->config->getColorSpace(working_space))
            return mtl_error_set(err, "colour config '%s' has no working space '%s'",
                                 c->path.c_str(), working_space);
        std::string key = std::string("d\x1f") + display + "\x1f" + view;
        auto cpu = c->processor(key, [&] {
            OCIO::DisplayViewTransformRcPtr t = OCIO::DisplayViewTransform::Create();
            t->setSrc(working_space);
            t->setDisplay(display);
            t->setView(view);
            return c->config->getProcessor(t)->getDefaultCPUProcessor();
        });
        apply(cpu, rgb, pixel_count);
        return 0;
    } catch (const std::exception &e) {
        return mtl_error_set(err, "cannot convert colours to display '%s' view '%s': %s", display,
                             view, e.what());
    } catch (...) {
        return mtl_error_set(err, "cannot convert colours to display '%s' view '%s': unknown error",
                             display, view);
    }
}

// The working space's name.
const char *mtl_color_working_space(void)
{
    return working_space;
}

} // extern "C"
