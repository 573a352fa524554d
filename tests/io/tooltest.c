/* tooltest.c - the shared io test helpers of tooltest.h. */
#include "tooltest.h"
#include "check.h"

#include <cairo.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

const char *tt_path(const char *dir, const char *name)
{
    static char buf[8][600];
    static int next = 0;
    char *b = buf[next++ % 8];
    snprintf(b, sizeof buf[0], "%s/%s", dir, name);
    return b;
}

int tt_run(const char *cmd, char *out, size_t n)
{
    char full[4096];
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    FILE *p = popen(full, "r");
    size_t got = p ? fread(out, 1, n - 1, p) : 0;
    out[got] = 0;
    int st = p ? pclose(p) : -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

void tt_expect(const char *out, const char *want)
{
    CHECK(strstr(out, want) != NULL, "output lacks \"%s\":\n%s", want, out);
}

long tt_count_color(const char *png, int *w, int *h, int r, int g, int b)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(png);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(s);
        return -1;
    }
    *w = cairo_image_surface_get_width(s);
    *h = cairo_image_surface_get_height(s);
    int stride = cairo_image_surface_get_stride(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    long n = 0;
    for (int y = 0; y < *h; y++)
        for (int x = 0; x < *w; x++) {
            uint32_t px = *(const uint32_t *)(d + (size_t)y * (size_t)stride + 4 * (size_t)x);
            int pr = (px >> 16) & 255, pg = (px >> 8) & 255, pb = px & 255;
            n += abs(pr - r) < 6 && abs(pg - g) < 6 && abs(pb - b) < 6;
        }
    cairo_surface_destroy(s);
    return n;
}

long tt_check_png(const char *path, int want_w, int want_h, int r, int g, int b)
{
    int w = 0, h = 0;
    FILE *f = fopen(path, "rb");
    unsigned char sig[8] = { 0 };
    CHECK(f && fread(sig, 1, 8, f) == 8 && memcmp(sig, "\x89PNG\r\n\x1a\n", 8) == 0,
          "%s is a PNG file", path);
    if (f)
        fclose(f);
    long n = tt_count_color(path, &w, &h, r, g, b);
    CHECK(n >= 0 && w == want_w && h == want_h, "%s: %d x %d, want %d x %d", path, w, h, want_w,
          want_h);
    long white = tt_count_color(path, &w, &h, 255, 255, 255);
    CHECK(white < (long)w * h * 97 / 100, "%s is not blank (%ld white pixels)", path, white);
    return n;
}
