/* xdmf_check.h - resolves a record's XDMF sidecar the way an XDMF reader
 * (ParaView) would, for the io tests: parses it with GLib's GMarkup, checks
 * every referenced HDF5 dataset exists with the declared dimensions, and
 * compares every attribute's hyperslab with the record reader's field of that
 * grid's step. Records of synth.h only (t = step * SYN_DT). */
#ifndef BCT_TEST_XDMF_CHECK_H
#define BCT_TEST_XDMF_CHECK_H

typedef struct xdmf_summary {
    int parsed;                     /* the file was read and is well formed */
    int collection, grids, times, times_increase, times_ok;
    int topology_ok, geometry_ok, attributes;
    int refs, refs_ok;              /* HDF DataItems; those naming an existing
                                     * dataset of the record with its true dims */
    int values_checked, values_ok;  /* attribute hyperslab == reader's field */
    int first_step, last_step;      /* of the grids, in document order */
} xdmf_summary;

/* Fills s from the sidecar xdmf of the record h5 (any path; the sidecar must
 * reference h5's base name). */
void xdmf_check(const char *xdmf, const char *h5, xdmf_summary *s);

#endif
