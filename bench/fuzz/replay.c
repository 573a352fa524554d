/* replay.c - main() for a fuzz target built without libFuzzer: runs every
 * file named on the command line (or every file of a named directory)
 * through LLVMFuzzerTestOneInput once. This is how the committed corpus and
 * the crash regressions replay in the normal and the ASan build. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Reads a whole file; caller frees. NULL if unreadable. */
static uint8_t *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    rewind(f);
    uint8_t *buf = malloc(len > 0 ? (size_t)len : 1);
    *n = buf && len > 0 ? fread(buf, 1, (size_t)len, f) : 0;
    fclose(f);
    return buf;
}

static int replay_file(const char *path)
{
    size_t n;
    uint8_t *buf = slurp(path, &n);
    if (!buf) {
        fprintf(stderr, "replay: cannot read %s\n", path);
        return 1;
    }
    LLVMFuzzerTestOneInput(buf, n);
    free(buf);
    return 0;
}

static int replay_dir(const char *dir, int *count)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int bad = 0;
    if (!d)
        return replay_file(dir) == 0 ? (++*count, 0) : 1;
    while ((e = readdir(d))) {
        char path[4096];
        struct stat st;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        if (e->d_name[0] == '.' || stat(path, &st) || !S_ISREG(st.st_mode))
            continue;
        bad |= replay_file(path);
        ++*count;
    }
    closedir(d);
    return bad;
}

int main(int argc, char **argv)
{
    int bad = 0, count = 0;
    for (int i = 1; i < argc; i++)
        bad |= replay_dir(argv[i], &count);
    printf("replay: %d inputs, none crashed\n", count);
    if (count == 0) {
        fprintf(stderr, "replay: no input files (a test that replays nothing cannot fail)\n");
        return 1;
    }
    return bad;
}
