/* synth.h - a synthetic run record for the io tests: a spherical wound on a
 * small HCP lattice that shrinks step by step, with strain-energy and TGF
 * fields whose values are known in closed form, so every number read back
 * can be checked exactly. */
#ifndef BCT_TEST_SYNTH_H
#define BCT_TEST_SYNTH_H

#include "record.h"
#include "hcp.h"

#define SYN_NX 20
#define SYN_NY 22
#define SYN_NZ 18
#define SYN_R  0.5          /* mm */
#define SYN_WOUND 3.2       /* mm, initial wound radius */
#define SYN_DT 0.5          /* days per step */

/* The meta every synthetic record uses (static strings). */
void syn_meta(bct_record_meta *m);
void syn_lattice(bct_hcp *h);

/* Cavity of step s: sites within radius syn_radius(s) of the wound centre
 * (the shape of step s % nsteps).
 * c->i/j/k are malloc'ed (free with bct_record_cavity_free). */
double syn_radius(int step, int nsteps);
void syn_cavity(int step, int nsteps, bct_cavity *c);
void syn_row(int step, int nsteps, const bct_cavity *c, bct_record_row *row);

/* Field values at lattice site (i,j,k) of step s: exact, float-representable. */
float syn_strain(int step, int i, int j, int k);
float syn_tgf(int step, int i, int j, int k);
/* The TGF grid is sent as a sub-box (offset 2,3,4; size 10 x 9 x 8) to test
 * expansion; outside it the record holds 0. */
int syn_tgf_in_box(int i, int j, int k);

/* syn_strain over the whole lattice (lattice index order), malloc'ed. */
float *syn_strain_lattice(int step);

/* Writes a whole record of nsteps steps (0..nsteps-1) to path (force). */
int syn_write(const char *path, int nsteps, bct_error *err);
/* The same with meta m, each step written by step (syn_step, syn_append_outcome). */
typedef int (*syn_step_fn)(bct_record *r, int step, int nsteps, bct_error *err);
int syn_write_with(const char *path, int nsteps, const bct_record_meta *m, syn_step_fn step,
                   bct_error *err);
/* Writes step s (cavity, fields, row) into an open record. */
int syn_step(bct_record *r, int step, int nsteps, bct_error *err);

/* In a forked child: the synthetic record created at path (force), or the
 * child exits with status 2 and the error on stderr. Caller owns it. */
bct_record *syn_child_create(const char *path);

/* Forks a child that writes the synthetic record (shapes of 40 steps) to
 * path step after step until it is killed, writing each finished step's
 * number to a pipe whose read end goes to *ack_fd. Returns the child's pid. */
int syn_spawn_writer(const char *path, int *ack_fd);
/* Reads acknowledgements until step `until` was reported; returns the last. */
int32_t syn_wait_acks(int fd, int32_t until);
/* SIGKILLs the writer, reads the acknowledgements still in the pipe (steps
 * that finished too), reaps the child and closes fd. Returns the last
 * acknowledged step (at least acked); *status gets waitpid's status. */
int32_t syn_kill_writer(int pid, int fd, int32_t acked, int *status);

/* ---- the healed-breast outcome (synth_outcome.c) ------------------------- */

/* Skin nodes: SYN_SKIN_NT rings of SYN_SKIN_NP nodes on a sphere of radius
 * SYN_SKIN_R mm about the origin, polar angle measured from the anterior pole
 * +y. The healed skin is the pre-op one moved inward along the normal by
 * syn_dent(s) * cos^2(90 deg * angle / 40 deg) within 40 deg of the pole (a
 * dent), so the signed distance there is negative and 0 elsewhere. */
#define SYN_SKIN_NT 12
#define SYN_SKIN_NP 24
#define SYN_SKIN_N (SYN_SKIN_NT * SYN_SKIN_NP)
#define SYN_SKIN_R 60.0
#define SYN_OUTCOME_EVERY 3     /* steps with an outcome: 0, 3, 6, ... */
double syn_dent(int step);
/* The outcome of step s: the skin above; values[q] = q + s / 8, except the
 * dent depth, which is the largest inward distance of the skin. o->skin is
 * malloc'ed: free((float *)o->skin). */
void syn_outcome(int step, bct_outcome *o);
/* Step s as the logger records it (bct_record_append): the cavity and the
 * strain grid, carrying syn_outcome(s) when s % SYN_OUTCOME_EVERY == 0. */
int syn_append_outcome(bct_record *r, int step, int nsteps, bct_error *err);
/* A whole record of nsteps such steps (force). */
int syn_write_outcome(const char *path, int nsteps, bct_error *err);

#endif
