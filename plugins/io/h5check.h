/* h5check.h - checksummed HDF5 datasets and their verification, shared by
 * the checkpoints (plugins/io/checkpoint.c) and the run record (plugins/io): every
 * chunk carries a Fletcher32 checksum (H5Pset_fletcher32, which needs
 * chunked datasets), which HDF5 checks on every read; a full read of every
 * dataset is then a verification of the file's data. Metadata (object
 * headers, attributes, B-trees) has checksums of its own when the file is
 * written in the latest format (H5F_LIBVER_LATEST as the lower bound). */
#ifndef BCT_H5CHECK_H
#define BCT_H5CHECK_H

#include <hdf5.h>

/* Adds a Fletcher32 checksum to every chunk of datasets created with dcpl. */
int bct_h5_checksum(hid_t dcpl);

/* Writes a dataset of shape dims (rank dimensions) of type at path, chunked
 * along the first dimension with a checksum per chunk (an empty one has no
 * data to protect: contiguous). */
int bct_h5_write_checked(hid_t loc, const char *path, hid_t type, int rank, const hsize_t *dims,
                         const void *data);

/* The innermost message of the current HDF5 error stack (what failed, e.g.
 * "data error detected by Fletcher32 checksum", "truncated file: ..."),
 * or fallback, into buf (200 bytes); returns buf. */
const char *bct_h5_error(char *buf, const char *fallback);

/* Called for each dataset of a verified file: why is NULL when it read
 * back whole, else what failed (HDF5's innermost message). */
typedef void (*bct_h5_verify_fn)(const char *name, const char *why, void *ctx);

/* Reads every dataset of file in full (so each chunk's checksum is
 * checked) and every attribute of every group and dataset; each (may be
 * NULL) is called for every dataset and for a group only when it is bad
 * (name "." for the root). Returns the number of objects that failed, or -1
 * if the file's objects cannot be walked. */
int bct_h5_verify(hid_t file, bct_h5_verify_fn each, void *ctx);

#endif
