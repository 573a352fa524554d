/* fe_healed.h - the tissue that forms in the cavity, and the fluid that holds
 * it open (the healed-breast issue; DESIGN 7.4; thesis ch. 2 for the
 * biology). Each step, from the healing side's cavity, it decides which
 * elements of the FE model are
 *   - cavity: removed, or seroma fluid while the seroma lasts;
 *   - healed: scar tissue born stress-free in the deformed configuration of
 *     its nodes (or, as before, in the reference: birth = reference), whose
 *     shear modulus grows from granulation tissue to scar with its age and
 *     whose natural shape contracts (F = Fe Fg, Fg = theta(age) I) from the
 *     onset of myofibroblast activity;
 *   - tissue: what was never removed.
 * and sets the seroma's target volume. Parameters and their sources:
 * plugins/mechanics/README.md. */
#ifndef FE_HEALED_H
#define FE_HEALED_H

#include "fe_model.h"

enum { FE_BIRTH_CURRENT = 0, FE_BIRTH_REFERENCE = 1 };

typedef struct fe_healed_opts {
    int    birth;               /* FE_BIRTH_CURRENT or FE_BIRTH_REFERENCE */
    int    scar;                /* healed tissue has the scar material below */
    double mu_gran, mu_scar;    /* Pa: shear modulus at birth and when mature */
    double nu_scar;
    double tau_mature_days;     /* mu(age) = mu_scar - (mu_scar - mu_gran) exp(-age / tau) */
    double contraction;         /* linear contraction strain when complete; 0 = off */
    double t_onset_days;        /* age at which contraction starts */
    double tau_contract_days;   /* theta = 1 - c (1 - exp(-(age - onset) / tau)) */
    double mu_fluid, nu_fluid;  /* Pa: the seroma's regularising shear modulus */
} fe_healed_opts;

typedef struct fe_healed {
    fe_healed_opts o;
    const bct_domain *dom;      /* borrowed: the seroma keys */
    double  *birth_day;         /* ne: day the element healed; NAN: never removed or in the cavity */
    double  *xb;                /* 12 ne: natural node positions at birth (m) */
    uint8_t *in_cavity;         /* ne: element in the cavity now */
    uint8_t *was_cavity;        /* ne: element in the cavity at some step */
    uint8_t *pending;           /* ne: born in the coming solve; xb set after it */
    double  *theta;             /* ne: contraction factor of the natural shape now (1: none) */
    double   v_cavity0;         /* m^3: reference volume of the first cavity */
    double   fraction;          /* seroma fraction of this step */
} fe_healed;

/* Reads the keys of fe_healed_opts (README.md) from p. */
int fe_healed_read(fe_healed_opts *o, bct_params *p, bct_error *err);

/* Caller owns; fe_healed_destroy. NULL when out of memory. */
fe_healed *fe_healed_create(const fe_healed_opts *o, const bct_domain *dom, size_t ne);
void       fe_healed_destroy(fe_healed *H);

/* Before the solve of a step at t_days: cavity[e] = 1 for the elements in
 * the healing side's cavity now. Sets M->active, fluid, born, own materials,
 * natural shapes of contracting scar and the seroma target. Returns 1 when
 * the model changed (a solve is needed), else 0. */
int fe_healed_update(fe_healed *H, fe_model *M, const uint8_t *cavity, double t_days);

/* After the solve: the elements born in it keep their natural shape as
 * their birth shape (contraction scales it later). */
void fe_healed_after_solve(fe_healed *H, const fe_model *M);

/* Checkpoint: the state above and the model's seroma multiplier, as named
 * blobs; load restores the natural shapes and materials. 0 or -1. */
int fe_healed_save(const fe_healed *H, const fe_model *M, bct_state_writer *w);
int fe_healed_load(fe_healed *H, fe_model *M, bct_state_reader *r, double t_days);

/* Reference volume of the healed (scar) elements and their volume now (m^3). */
void fe_healed_volumes(const fe_healed *H, const fe_model *M, double *v_ref, double *v_now);

#endif
