/* record_xdmf.h - the XDMF 3 sidecar of a record (private to the record
 * writer, record.c): run.xdmf, the XML that ParaView's XDMF 3 reader and
 * meshio open, and run.xdmf.hdf5, the data the XML points to that the record
 * itself cannot hold in the form those readers take:
 *   /cells              int32 (cells x 8): the lattice as hexahedra between
 *                       neighbouring sites (HCP rows are shifted by r, which
 *                       only skews them); a lattice thinner than 2 sites on
 *                       an axis is a cloud of vertices (Polyvertex, cells x 1)
 *   /cavity/step_N      uint8 (nz, ny, nx): 1 at the empty wound sites of step N
 *   /<field>/slot_K     virtual dataset (nz, ny, nx) = row K of the record's
 *                       /fields/<field> (no copy; meshio reads no hyperslab)
 * One temporal collection, one grid per recorded step with its day: the
 * lattice (geometry = the record's /lattice/xyz) and, as node attributes,
 * the cavity of the step and the latest field at or before it. The data file
 * is appended step by step (with HDF5 file locking off, so a viewer holding
 * it open never stops a run); the XML is rewritten whole and renamed in. */
#ifndef BCT_RECORD_XDMF_H
#define BCT_RECORD_XDMF_H

#include <stddef.h>
#include <stdint.h>

#include "record.h"

typedef struct bct_xdmf bct_xdmf;

/* A fresh sidecar pair for the record h5_path (run.h5 -> run.xdmf and
 * run.xdmf.hdf5; any other name gets .xdmf appended): creates the data file
 * with /cells and writes the XML with the bare lattice. Caller owns the
 * result (bct_xdmf_destroy). NULL with err set on failure. */
bct_xdmf *bct_xdmf_create(const char *h5_path, const int dims[3], bct_error *err);
void bct_xdmf_destroy(bct_xdmf *x);
const char *bct_xdmf_path(const bct_xdmf *x);

/* The cavity of `step`, kept until bct_xdmf_step (c's arrays are not kept). */
void bct_xdmf_cavity(bct_xdmf *x, int32_t step, const bct_cavity *c);
/* Field f was stored in row `slot` of /fields/<f> for `step`. */
int bct_xdmf_field(bct_xdmf *x, int f, int32_t step, size_t slot, bct_error *err);
/* The step's row is in the record: its cavity and new fields go to the data
 * file, its grid (day t_days) to the XML, which is rewritten. */
int bct_xdmf_step(bct_xdmf *x, int32_t step, double t_days, bct_error *err);

#endif
