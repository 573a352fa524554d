/* h5flip.c - `h5flip FILE DATASET`: flips one bit in the stored data of a
 * dataset (the middle byte of its first chunk, or of its contiguous
 * storage), the way a bad sector or a stray write would, for the tests of
 * checkpoint and record checksums. Prints the file offset flipped. Exit 0,
 * 1 when the dataset has no stored data or the file cannot be written. */
#include <hdf5.h>
#include <stdio.h>

/* File offset and size of ds's stored data (first chunk if chunked). */
static int storage(hid_t ds, haddr_t *addr, hsize_t *size)
{
    hid_t p = H5Dget_create_plist(ds);
    int chunked = H5Pget_layout(p) == H5D_CHUNKED;
    H5Pclose(p);
    if (!chunked) {
        *addr = H5Dget_offset(ds);
        *size = H5Dget_storage_size(ds);
        return *addr == HADDR_UNDEF ? -1 : 0;
    }
    hsize_t off[H5S_MAX_RANK];
    unsigned mask;
    hid_t fs = H5Dget_space(ds);
    herr_t rc = H5Dget_chunk_info(ds, fs, 0, off, &mask, addr, size);
    H5Sclose(fs);
    return rc < 0 ? -1 : 0;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: h5flip FILE DATASET\n");
        return 2;
    }
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    hid_t f = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t ds = f < 0 ? -1 : H5Dopen2(f, argv[2], H5P_DEFAULT);
    int rc = ds < 0 ? -1 : storage(ds, &addr, &size);
    if (ds >= 0)
        H5Dclose(ds);
    if (f >= 0)
        H5Fclose(f);
    if (rc || size == 0) {
        fprintf(stderr, "h5flip: %s: %s has no stored data\n", argv[1], argv[2]);
        return 1;
    }
    long at = (long)(addr + size / 2);
    FILE *fp = fopen(argv[1], "r+b");
    int c = fp && fseek(fp, at, SEEK_SET) == 0 ? fgetc(fp) : EOF;
    if (c == EOF || fseek(fp, at, SEEK_SET) != 0 || fputc(c ^ 0x08, fp) == EOF || fclose(fp) != 0) {
        fprintf(stderr, "h5flip: %s: cannot flip byte %ld\n", argv[1], at);
        return 1;
    }
    printf("%ld\n", at);
    return 0;
}
