/* record.h - the run record: one HDF5 file per run holding the run's identity
 * (config, seed, plugins, lattice), one row per step of summary series, the
 * cavity point sets and the strain-energy/TGF fields, plus an XDMF 3 sidecar
 * (record_xdmf.h) so ParaView and meshio open the lattice, cavity and fields. Written in SWMR mode and flushed after every step
 * so a reader can follow a growing file and a SIGKILLed run keeps every step
 * that finished. DESIGN section 8.
 *
 * Layout (format_version 1):
 *   /                 attributes run_id, config, seed, format_version, creator,
 *                     plugin_<role>, plugin_version_<role>, lattice_dims (nx,ny,nz),
 *                     site_radius_mm, origin_mm, wound_center_mm, wound_radius_mm,
 *                     dt_days, units
 *   /series/<name>    extendible, one row per step, attribute "unit":
 *                     step, t_days, volume_mm3, centroid_mm (n x 3),
 *                     diameters_mm (n x 3), cells, strain_max, closed,
 *                     wall_s_mechanics, wall_s_tgf, wall_s_healing
 *   /fields/<f>       f = strain_energy | tgf: float32 (steps, nz, ny, nx) over the
 *                     whole lattice, one chunk per step (not compressed: it does
 *                     not pay, plugins/io/README.md); <f>_step (int32)
 *                     and <f>_max (value before normalisation) index it
 *   /cavity/ijk       int32 (n x 3), all steps' empty wound sites concatenated;
 *                     /cavity/offsets (int64 start row), /cavity/counts, /cavity/steps
 *   /lattice/xyz      float32 (nx*ny*nz x 3) site positions (eq. 3.1), for XDMF
 *   /outcome/step     int32, one entry per mechanics step that reported a healed-
 *                     breast outcome (bct_outcome, bct_plugin.h); with it, one
 *                     float64 dataset per bct_outcome_names[i] (attribute "unit")
 *   /outcome/skin     float32 (rows x BCT_SKIN_STRIDE): the skin nodes of every
 *                     entry concatenated (pre-op xyz, healed xyz, signed distance,
 *                     node area); /outcome/skin_offsets (int64), skin_counts (int32)
 *                     index it per entry like /cavity/offsets, counts
 *   Records written before /outcome existed have no such group (format_version
 *   is still 1): readers report no outcome; resuming one adds the group.
 *
 * The library turns off HDF5's automatic error printing (H5Eset_auto) for the
 * whole process; every failure comes back as a bct_error whose message names
 * the file and quotes the HDF5 error stack. */
#ifndef BCT_RECORD_H
#define BCT_RECORD_H

#include <stddef.h>
#include <stdint.h>

#include "bct_plugin.h"

#define BCT_RECORD_FORMAT_VERSION 1

/* Roles, in the order of bct_record_meta.plugins[] and of the wall_s series. */
/* BCT_ROLE_MECHANICS/TGF/HEALING come from bct_plugin.h. */
enum { BCT_ROLES = 4 };
extern const char *const bct_record_role_names[BCT_ROLES];

/* Fields a record can hold, in this order. */
enum { BCT_FIELD_STRAIN_ENERGY = 0, BCT_FIELD_TGF = 1, BCT_FIELDS = 2 };
extern const char *const bct_record_field_names[BCT_FIELDS];
/* Index of a field name in bct_record_field_names, or -1. */
int bct_record_field_index(const char *name);

typedef struct bct_record bct_record;

typedef struct bct_record_meta {
    const char *run_id, *config_text;       /* full INI text */
    uint64_t seed;
    /* By role (mechanics, tgf, healing, unused); NULL = role absent. */
    const char *plugins[BCT_ROLES], *plugin_versions[BCT_ROLES];
    int dims[3];                            /* lattice nx, ny, nz */
    double site_radius_mm;
    double origin_mm[3];
    double wound_center_mm[3], wound_radius_mm, dt_days;
    double wound_axes_mm[3];    /* ellipsoid semi-axes, all 0 = sphere (bct_domain) */
    /* Unit of each field's stored values; NULL = "1" (normalised to [0,1]). */
    const char *field_units[BCT_FIELDS];
    /* Unit of each field before normalisation (bct_grid.unit_raw: the
     * mechanics' "J/m^3"), of /fields/<f>_max and, for the strain energy,
     * /series/strain_max; NULL = unknown ("1"). */
    const char *field_raw_units[BCT_FIELDS];
} bct_record_meta;

typedef struct bct_record_row {
    int32_t step;
    double t_days, volume_mm3, centroid_mm[3], diameters_mm[3];
    int64_t cells;
    double strain_max;
    double wall_s[3];                       /* mechanics, tgf, healing */
    int32_t closed;                         /* 1 once the cavity is closed */
} bct_record_row;

/* Fills the lattice, wound, dt, seed and run id of m from the run's domain;
 * run_id points into d. The caller sets config_text, plugins and units. */
void bct_record_meta_from_domain(bct_record_meta *m, const bct_domain *d);

/* ---- writing ------------------------------------------------------------ */

/* 0 if a record may be created at path: it does not exist, or force; else
 * -1 with err naming it (what bct_record_create refuses first). */
int bct_record_check_path(const char *path, int force, bct_error *err);
/* Creates path (and its XDMF sidecar); refuses to overwrite an existing file
 * unless force. All datasets are created here, then SWMR writing starts.
 * Caller owns the result; bct_record_close flushes and frees it. NULL on error. */
bct_record *bct_record_create(const char *path, const bct_record_meta *m, int force,
                              bct_error *err);
/* Opens an existing record to write more steps into it (resuming a stopped
 * or killed run from the checkpoint of step keep_through): drops every row of
 * a step > keep_through and every cavity and field of a step after the last
 * kept row (those of an unfinished step too), shrinking the datasets, then
 * continues in SWMR mode exactly like a record from bct_record_create; the
 * XDMF sidecar is rewritten for the kept fields. keep_through = -1 keeps
 * nothing. Works on a file whose writer was killed (clears the superblock's
 * "open for writing" flags as h5clear -s does), so the writer must really be
 * gone: HDF5 cannot tell (a SWMR writer holds no file lock). Refuses a
 * missing, non-HDF5, truncated, foreign or newer-version file like
 * bct_record_open, with a message naming the file. Steps written next must be
 * greater than bct_record_last_step. Caller owns the result (close with
 * bct_record_close). NULL on error. */
bct_record *bct_record_reopen(const char *path, int32_t keep_through, bct_error *err);
/* The step of the last row written or kept, -1 if there is none. */
int32_t bct_record_last_step(const bct_record *r);
/* Appends the cavity point set of a step. c->i/j/k must lie in the lattice. */
int bct_record_cavity(bct_record *r, int32_t step, const bct_cavity *c, bct_error *err);
/* Appends the healed-breast outcome of a step: its values and its
 * o->n_skin skin nodes (o->skin, BCT_SKIN_STRIDE floats each; nothing of o
 * is kept after the call). Steps need not have one; bct_record_append calls
 * this for a strain grid that carries an outcome. */
int bct_record_outcome(bct_record *r, int32_t step, const bct_outcome *o, bct_error *err);
/* Appends a field of a step, unless it equals the last one stored under name
 * (then nothing is stored: readers take the latest field at or before a
 * step). name is "strain_energy" or "tgf"; g must have the
 * BCT_GRID_LATTICE layout; its sub-box is expanded to the whole lattice
 * (sites outside the box are 0). */
int bct_record_field(bct_record *r, const char *name, int32_t step, const bct_grid *g,
                     bct_error *err);
/* Flushes the cavity and fields appended since the last row, then appends a
 * row to every series and flushes again (H5Fflush), so a row in the file
 * means its step's data is too (what bct_record_reopen relies on after a
 * kill); then adds the step to the XDMF sidecar (its cavity, new fields). Steps must increase from
 * row to row (a repeated or older step is refused). */
int bct_record_step(bct_record *r, const bct_record_row *row, bct_error *err);
/* One whole step as the coupling produced it: the cavity, the fields that
 * were computed in this step (NULL when not), the strain grid's outcome
 * when it has one, and the row built from them (strain_max from the strain
 * grid's max_value). Then flushes. */
int bct_record_append(bct_record *r, int32_t step, double t_days, const bct_cavity *c,
                      const bct_grid *strain, const bct_grid *tgf, const double wall_s[3],
                      bct_error *err);
/* Flushes, closes and frees r (also on error). NULL is a no-op. */
int bct_record_close(bct_record *r, bct_error *err);
/* The sidecar's path, owned by r. */
const char *bct_record_xdmf_path(const bct_record *r);

/* ---- reading ------------------------------------------------------------ */

/* Copies the record at src as it stands (read in SWMR mode if its writer is
 * still appending) to a new, closed file dst that any HDF5 tool opens
 * (h5dump, h5ls): the root attributes and every group. Refuses an existing
 * dst unless force. The copy's dimension scales point nowhere (HDF5 copies
 * no object reference between files); a series may have one row more than
 * another when a step was being appended. 0, or -1 with err naming the file. */
int bct_record_snapshot(const char *src, const char *dst, int force, bct_error *err);

typedef struct bct_record_reader bct_record_reader;

/* Opens a record for reading (SWMR read when the writer has not closed it).
 * Refuses a missing, non-HDF5, truncated, foreign (not a bct record) or
 * newer-version file with a message naming the file and what is wrong.
 * Caller owns the result; free with bct_record_reader_close. */
bct_record_reader *bct_record_open(const char *path, bct_error *err);
void bct_record_reader_close(bct_record_reader *rd);

/* Reads every dataset of the record at path in full, so that each chunk's
 * Fletcher32 checksum is checked (records from before the checksums have
 * none: only unreadable data shows), calling each(name, why, ctx) per
 * dataset, why NULL when it read back. Returns the number that did not, or
 * -1 with err naming the file when it does not open (`bct info --verify`). */
typedef void (*bct_record_verify_fn)(const char *name, const char *why, void *ctx);
int bct_record_verify(const char *path, bct_record_verify_fn each, void *ctx, bct_error *err);

/* Re-reads the series and indexes of a file that is still growing (SWMR). */
int bct_record_reader_refresh(bct_record_reader *rd, bct_error *err);

/* Strings inside point into rd; valid until bct_record_reader_close. */
const bct_record_meta *bct_record_reader_meta(const bct_record_reader *rd);
int bct_record_reader_format_version(const bct_record_reader *rd);
/* 1 if the writer closed the file; 0 if it is still being written or the
 * writer died (the file then opens in SWMR read mode only). */
int bct_record_reader_complete(const bct_record_reader *rd);
const char *bct_record_reader_units(const bct_record_reader *rd);
/* The "unit" attribute of /fields/<name>, "" if unknown. Owned by rd. */
const char *bct_record_reader_field_unit(const bct_record_reader *rd, const char *name);
/* The string attribute name of the root ("bct_version", "bct_commit": the
 * build that wrote the record), malloc'd (caller frees); NULL when absent. */
char *bct_record_reader_root_string(const bct_record_reader *rd, const char *name);

/* The CF units of /fields/<name>_max: the field before normalisation
 * ("J m-3"); "" for a record from before units. Owned by rd. */
const char *bct_record_reader_field_raw_unit(const bct_record_reader *rd, const char *name);

/* Rows that every series holds (a kill between two series writes leaves the
 * shorter length). Owned by rd. */
const bct_record_row *bct_record_reader_rows(const bct_record_reader *rd, size_t *n);

/* The simulated day of a step: its row's t_days, step * dt_days without a row. */
double bct_record_reader_step_day(const bct_record_reader *rd, int32_t step);

/* The step of the last row, -1 if the record has no row. */
int32_t bct_record_reader_last_step(const bct_record_reader *rd);

/* Steps that have a cavity point set / a field, ascending as written. Owned by rd. */
const int32_t *bct_record_reader_cavity_steps(const bct_record_reader *rd, size_t *n);
const int32_t *bct_record_reader_field_steps(const bct_record_reader *rd, const char *name,
                                             size_t *n);

/* The cavity of a step: fills c (dims, radius, origin from the lattice; the
 * summary from the row of that step if there is one) and allocates c->i/j/k,
 * which the caller frees with bct_record_cavity_free. Returns 1 when found,
 * 0 when the record has no cavity for that step, -1 on error. */
int bct_record_reader_cavity(bct_record_reader *rd, int32_t step, bct_cavity *c,
                             bct_error *err);
void bct_record_cavity_free(bct_cavity *c);

/* The field of a step over the whole lattice (nx*ny*nz floats, lattice index
 * order), malloc'ed into *values (caller frees); *max_value gets the value
 * before normalisation. Returns 1 when found, 0 when absent, -1 on error. */
int bct_record_reader_field(bct_record_reader *rd, const char *name, int32_t step,
                            float **values, double *max_value, bct_error *err);

/* Steps that have a healed-breast outcome, ascending as written; n = 0 (and
 * NULL) for a record without /outcome. Owned by rd. */
const int32_t *bct_record_reader_outcome_steps(const bct_record_reader *rd, size_t *n);
/* The outcome values of a step (BCT_OUT_* order) into values. Returns 1
 * when found, 0 when that step has none. No allocation. */
int bct_record_reader_outcome(const bct_record_reader *rd, int32_t step,
                              double values[BCT_OUTCOME_N]);
/* The skin nodes of a step's outcome: *n nodes of BCT_SKIN_STRIDE floats
 * each, malloc'ed into *skin (caller frees, also when *n is 0). Returns 1
 * when found, 0 when that step has no outcome (*skin NULL), -1 on error. */
int bct_record_reader_outcome_skin(bct_record_reader *rd, int32_t step, float **skin,
                                   int32_t *n, bct_error *err);

#endif
