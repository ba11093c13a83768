/* The model file's checksums (doc/model-format.md): FNV-1a 32 of format
 * versions 2 to 4 (byte-serial: about 6 instructions a byte, 31 M for the
 * shipped 5 MB model) and XXH3-64 of version 5 on (libxxhash's XXH3_64bits,
 * inlined from Debian's libxxhash-dev header: about 0.7 instructions a
 * byte, no library to load). */
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "shape_internal.h"

uint32_t ft__sm_fnv1a(const uint8_t *p, size_t n)
{
    uint32_t h = 2166136261u;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 16777619u;
    }
    return h;
}

uint64_t ft__sm_xxh3(const uint8_t *p, size_t n)
{
    return (uint64_t)XXH3_64bits(p, n);
}
