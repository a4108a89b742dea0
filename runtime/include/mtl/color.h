/*
 * mtl/color.h - colour conversion through OpenColorIO.
 *
 * Every colour mtl stores is scene-linear in the working space lin_rec709
 * (linear light, Rec.709 primaries, D65 white). This header converts pixel or
 * parameter values between the colour spaces of an OpenColorIO configuration
 * (for srgb() literals and textures) and from the working space to a display
 * (for previews). The shipped configuration, runtime/config.ocio, defines
 * lin_rec709, ACEScg, ACES2065-1, ACEScct, srgb_texture and raw, and the sRGB
 * display with the views Standard, ACES and Raw.
 *
 * Values are RGB triples of 32-bit floats, converted in place. Every function
 * returns 0, or -1 with a message in *err (when err is not NULL); none prints,
 * exits or lets a C++ exception escape.
 *
 * Thread safety: a config may be used by any number of threads at once for
 * mtl_color_convert and mtl_color_to_display. Each config caches one processor
 * per conversion behind its own mutex, held only while the cache is looked up
 * or filled; pixels are converted outside it. Creating and destroying a config
 * must not race with other uses of that config.
 */
#ifndef MTL_COLOR_H
#define MTL_COLOR_H

#include <stddef.h>

#include "mtl/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A loaded OpenColorIO configuration with its processor cache; opaque. */
typedef struct mtl_color_config mtl_color_config;

/* Load and check a configuration. `path` names a .ocio file; when it is NULL
 * the file is, in order of preference: the one $OCIO names (when set and not
 * empty); the installed copy MTL_DATA_DIR "/config.ocio" (e.g.
 * /usr/local/share/mtl/config.ocio) when it exists; otherwise the source
 * tree's runtime/config.ocio. On success *out is the new config (free with
 * mtl_color_config_destroy); on failure *out is NULL. */
int mtl_color_config_create(const char *path, mtl_color_config **out, mtl_error *err);

/* Free a config made by mtl_color_config_create and set *c to NULL. A NULL c
 * or *c does nothing. */
void mtl_color_config_destroy(mtl_color_config **c);

/* The path of the file the config was loaded from (valid while c lives). */
const char *mtl_color_config_path(const mtl_color_config *c);

/* Convert `pixel_count` RGB triples at `rgb` in place from colour space
 * `from_space` to `to_space` (names, aliases or roles of the config). An
 * unknown space is an error that names it and lists the config's spaces;
 * rgb is then unchanged. pixel_count 0 does nothing (rgb may be NULL). */
int mtl_color_convert(const mtl_color_config *c, const char *from_space, const char *to_space,
                      float *rgb, size_t pixel_count, mtl_error *err);

/* Convert `pixel_count` RGB triples in place from the working space
 * (lin_rec709) to the encoded values of `display` seen through `view` (for
 * the shipped config: display "sRGB", views "Standard", "ACES" or "Raw"). An
 * unknown display or view is an error that lists the ones there are. */
int mtl_color_to_display(const mtl_color_config *c, const char *display, const char *view,
                         float *rgb, size_t pixel_count, mtl_error *err);

/* The name of the working space, "lin_rec709": the space of every colour in
 * a block and of rgb() in .mtl text. A static string. */
const char *mtl_color_working_space(void);

#ifdef __cplusplus
}
#endif

#endif /* MTL_COLOR_H */
