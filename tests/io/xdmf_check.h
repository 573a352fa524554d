/* xdmf_check.h - resolves a record's XDMF 3 sidecar the way an XDMF reader
 * (ParaView, meshio) would, for the io tests: parses it with GLib's GMarkup,
 * checks the version and every referenced HDF5 dataset (in the record or in
 * the sidecar's data file run.xdmf.hdf5) exists with the declared dimensions,
 * the cells are the lattice's hexahedra, and compares every attribute with
 * the record reader's cavity or field of that grid's step. Records of
 * synth.h only (t = step * SYN_DT). */
#ifndef BCT_TEST_XDMF_CHECK_H
#define BCT_TEST_XDMF_CHECK_H

typedef struct xdmf_summary {
    int parsed;                     /* the file was read and is well formed */
    int version3;                   /* <Xdmf Version="3.0"> */
    int collection, grids, times, times_increase, times_ok;
    int topology_ok, geometry_ok, attributes;
    int refs, refs_ok;              /* HDF DataItems; those naming an existing
                                     * dataset with its true dims */
    int cells_ok;                   /* /cells references whose first hexahedron is right */
    int values_checked, values_ok;  /* field attribute == reader's field of the step */
    int cavities, cavities_ok;      /* cavity attribute == reader's cavity of the step */
    int first_step, last_step;      /* of the grids, in document order */
} xdmf_summary;

/* Fills s from the sidecar xdmf of the record h5 (any path; the sidecar must
 * reference h5's base name and its own data file xdmf + ".h5"). */
void xdmf_check(const char *xdmf, const char *h5, xdmf_summary *s);

#endif
