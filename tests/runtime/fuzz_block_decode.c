/*
 * fuzz_block_decode.c - libFuzzer target for the .mtlb reader: any bytes
 * either decode to a block that validates, re-encodes, decodes to the same
 * record and prints as JSON, or are refused with a message. Never a crash.
 * Built with -Dfuzzers=true (clang); run: fuzz_block_decode -max_total_time=60
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "mtl/block.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_one(const uint8_t *data, size_t size)
{
    static mtl_block block, again;
    static unsigned char image[16384];
    mtl_error err;
    if (mtl_block_decode(data, size, "fuzz", &block, &err) != 0) {
        if (err.message[0] == '\0')
            abort(); /* a refusal always says why */
        return;
    }
    if (mtl_block_validate(&block, &err) != 0)
        abort();
    size_t n = mtl_block_encode(&block, image, sizeof image, &err);
    if (n == 0 || mtl_block_decode(image, n, "again", &again, &err) != 0 ||
        memcmp(&block, &again, sizeof block) != 0)
        abort();
    char *json = mtl_block_to_json(&block);
    free(json);
}

/* Each input as it is, and with its checksum made right, so that the fuzzer
 * also reaches the checks behind the checksum. */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    check_one(data, size);
    if (size < MTL_BLOCK_HEADER_SIZE || size > 65536)
        return 0;
    uint8_t *fixed = malloc(size);
    if (!fixed)
        return 0;
    memcpy(fixed, data, size);
    uint32_t crc = (uint32_t)crc32(crc32(0L, Z_NULL, 0), fixed + MTL_BLOCK_HEADER_SIZE,
                                   (uInt)(size - MTL_BLOCK_HEADER_SIZE));
    for (int i = 0; i < 4; i++)
        fixed[44 + i] = (uint8_t)(crc >> (8 * i));
    check_one(fixed, size);
    free(fixed);
    return 0;
}
