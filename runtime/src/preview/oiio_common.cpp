// oiio_common.cpp - oiio_common.h.

#include "oiio_common.h"

#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <random>
#include <unistd.h>

namespace mtl_oiio {

namespace {

// Attempts at finding an unused temporary name before giving up.
const int temp_name_attempts = 64;

// The folder of `path` ("." when it has none) and its last component.
void split_path(const std::string &path, std::string &folder, std::string &base)
{
    size_t slash = path.find_last_of('/');
    folder = slash == std::string::npos ? std::string(".") : path.substr(0, slash + 1);
    base = slash == std::string::npos ? path : path.substr(slash + 1);
}

// The extension of `base` with its dot ("" when it has none).
std::string extension(const std::string &base)
{
    size_t dot = base.find_last_of('.');
    return dot == std::string::npos || dot == 0 ? std::string() : base.substr(dot);
}

} // namespace

std::string oiio_error()
{
    std::string e = OIIO::geterror();
    return e.empty() ? std::string("unknown error") : e;
}

std::string make_temp(const char *path, mtl_error *err)
{
    std::string folder, base;
    split_path(path, folder, base);
    std::string dir = folder == "." ? std::string() : folder;
    std::random_device seed;
    std::mt19937 random(seed());
    int error_number = 0;
    for (int attempt = 0; attempt < temp_name_attempts; attempt++) {
        char tag[32];
        std::snprintf(tag, sizeof tag, ".tmp%08x", unsigned(random()));
        std::string name = dir + "." + base + tag + extension(base);
        int fd = open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            close(fd);
            return name;
        }
        error_number = errno;
        if (error_number != EEXIST)
            break;
    }
    mtl_error_set(err, "cannot write '%s': cannot create a temporary file in '%s': %s", path,
                  folder.c_str(), std::strerror(error_number));
    return std::string();
}

} // namespace mtl_oiio
