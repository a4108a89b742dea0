// oiio_common.h - what the two OpenImageIO files of the image module
// (image_io.cpp, texture_io.cpp) share: OIIO's error text, the largest image
// accepted, and the temporary file an atomic write goes through.
#ifndef MTL_OIIO_COMMON_H
#define MTL_OIIO_COMMON_H

#include <cstdint>
#include <string>

#include "mtl/error.h"

namespace mtl_oiio {

// Largest image accepted, in pixels: 2^28 (16k x 16k) keeps the float buffers
// (3 x 4 bytes a pixel, about 3 GiB) and every index inside size_t and int.
const uint64_t max_pixels = uint64_t(1) << 28;

// OIIO's pending global error text, cleared; "unknown error" when empty.
std::string oiio_error();

// A temporary file beside `path`, created empty (O_EXCL, so it is ours alone)
// with the umask's permissions: FOLDER/.BASE.tmpXXXXXXXX.EXT (the
// destination's extension, so that OIIO picks the same format). Returns its
// name, or "" with a message in *err.
std::string make_temp(const char *path, mtl_error *err);

} // namespace mtl_oiio

#endif // MTL_OIIO_COMMON_H
