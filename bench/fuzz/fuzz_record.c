/* fuzz_record.c - libFuzzer target: the HDF5 record reader on mutated small
 * records. The input is written to a temporary file (HDF5 reads paths, not
 * buffers), opened with bct_record_open as bct-info, bct-plot and --resume
 * do, and on success every cavity, field and outcome it indexes is read back.
 * Afterwards no HDF5 identifier may be open: the reader's resource check
 * (LeakSanitizer is off for this target, libhdf5 1.10 itself leaks on the
 * error paths of corrupt files). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <hdf5.h>

#include "record.h"

static char fuzz_path[256];

static void fuzz_remove(void)
{
    unlink(fuzz_path);
}

/* One temporary file per process, reused by every input. */
static const char *fuzz_file(void)
{
    if (!fuzz_path[0]) {
        const char *dir = getenv("TMPDIR");
        snprintf(fuzz_path, sizeof fuzz_path, "%s/bct-fuzz-record-%d.h5", dir ? dir : "/tmp", (int)getpid());
        atexit(fuzz_remove);
    }
    return fuzz_path;
}

static void fuzz_read_all(bct_record_reader *rd)
{
    size_t n;
    const int32_t *steps = bct_record_reader_cavity_steps(rd, &n);
    bct_error err = {0};
    for (size_t s = 0; s < n; s++) {
        bct_cavity c;
        if (bct_record_reader_cavity(rd, steps[s], &c, &err) == 1)
            bct_record_cavity_free(&c);
    }
    for (int f = 0; f < BCT_FIELDS; f++) {
        steps = bct_record_reader_field_steps(rd, bct_record_field_names[f], &n);
        for (size_t s = 0; s < n; s++) {
            float *v = NULL;
            double mx;
            bct_record_reader_field(rd, bct_record_field_names[f], steps[s], &v, &mx, &err);
            free(v);
        }
    }
    steps = bct_record_reader_outcome_steps(rd, &n);
    for (size_t s = 0; s < n; s++) {
        double v[BCT_OUTCOME_N];
        float *skin = NULL;
        int32_t nodes;
        bct_record_reader_outcome(rd, steps[s], v);
        bct_record_reader_outcome_skin(rd, steps[s], &skin, &nodes, &err);
        free(skin);
    }
    const bct_record_row *rows = bct_record_reader_rows(rd, &n);
    volatile double sink = 0;
    for (size_t r = 0; r < n; r++)
        sink += rows[r].volume_mm3;
    (void)sink;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file();
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size) {
        if (f)
            fclose(f);
        return 0;
    }
    fclose(f);
    bct_error err = {0};
    bct_record_reader *rd = bct_record_open(path, &err);
    if (rd) {
        fuzz_read_all(rd);
        bct_record_reader_close(rd);
    } else if (!strstr(err.msg, path)) {
        fprintf(stderr, "refusal does not name the file: %s\n", err.msg);
        abort();
    }
    ssize_t open_ids = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
    if (open_ids > 0) {
        fprintf(stderr, "the record reader left %zd HDF5 identifiers open\n", open_ids);
        abort();
    }
    return 0;
}
