/* digest.h - FNV-1a digests of payloads: what bit-identity checks compare
 * (in-process against the bus, a restart against an uninterrupted run). */
#ifndef BCT_DIGEST_H
#define BCT_DIGEST_H

#include <stddef.h>
#include <stdint.h>

#include "bct_plugin.h"

#define BCT_FNV_INIT 1469598103934665603ULL
/* FNV-1a 64-bit over bytes, continuing from h (start with BCT_FNV_INIT). */
uint64_t bct_fnv1a(uint64_t h, const void *data, size_t n);
uint64_t bct_grid_digest(uint64_t h, const bct_grid *g);
uint64_t bct_cavity_digest(uint64_t h, const bct_cavity *c);

#endif
