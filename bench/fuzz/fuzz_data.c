/* fuzz_data.c - libFuzzer target: the measured-data reader of bct fit and
 * bct diagnose (plugins/io/fit/data.h) on CSV text. The input is written to a
 * temporary .csv file (the reader takes paths) and read with bct_data_read;
 * an accepted series is walked, a refused one must name the file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "data.h"

static char fuzz_path[256];

static void fuzz_remove(void)
{
    unlink(fuzz_path);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!fuzz_path[0]) {
        const char *dir = getenv("TMPDIR");
        snprintf(fuzz_path, sizeof fuzz_path, "%s/bct-fuzz-data-%d.csv", dir ? dir : "/tmp", (int)getpid());
        atexit(fuzz_remove);
    }
    FILE *f = fopen(fuzz_path, "wb");
    if (!f)
        return 0;
    size_t put = fwrite(data, 1, size, f);
    fclose(f);
    if (put != size)
        return 0;
    bct_error err = {0};
    bct_data *d = bct_data_read(fuzz_path, &err);
    if (d) {
        volatile double sink = 0;
        for (size_t v = 0; v < d->n; v++)
            for (int o = 0; o < OBS_N; o++)
                sink += d->day[v] + (isnan(d->y[v][o]) ? 0 : d->y[v][o]) + d->method[v] + d->src_line[v];
        (void)sink;
        bct_data_destroy(d);
    } else if (!strstr(err.msg, fuzz_path)) {
        fprintf(stderr, "refusal does not name the file: %s\n", err.msg);
        abort();
    }
    return 0;
}
