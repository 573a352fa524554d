/* synth_outcome.c - the synthetic healed-breast outcome of synth.h (a dented
 * sphere of skin nodes) and records that carry it the way the logger
 * writes them. */
#include "synth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

double syn_dent(int step)
{
    return 1.0 + 0.5 * step;
}

/* Node (t, p): polar angle from +y, azimuth about y; fills its 8 floats. */
static void skin_node(int step, int t, int p, float *x)
{
    double dth = M_PI / SYN_SKIN_NT, dph = 2 * M_PI / SYN_SKIN_NP;
    double th = (t + 0.5) * dth, ph = p * dph, cap = 40 * M_PI / 180;
    double n[3] = { sin(th) * cos(ph), cos(th), sin(th) * sin(ph) };
    double c = th < cap ? cos(0.5 * M_PI * th / cap) : 0, dent = syn_dent(step) * c * c;
    for (int a = 0; a < 3; a++) {
        x[a] = (float)(SYN_SKIN_R * n[a]);
        x[3 + a] = (float)((SYN_SKIN_R - dent) * n[a]);
    }
    x[6] = (float)-dent;
    x[7] = (float)(SYN_SKIN_R * SYN_SKIN_R * sin(th) * dth * dph);
}

void syn_outcome(int step, bct_outcome *o)
{
    float *skin = malloc(SYN_SKIN_N * BCT_SKIN_STRIDE * sizeof *skin);
    double deepest = 0;
    for (int t = 0; t < SYN_SKIN_NT; t++)
        for (int p = 0; p < SYN_SKIN_NP; p++) {
            float *x = skin + (size_t)(t * SYN_SKIN_NP + p) * BCT_SKIN_STRIDE;
            skin_node(step, t, p, x);
            deepest = fmax(deepest, -x[6]);
        }
    for (int q = 0; q < BCT_OUTCOME_N; q++)
        o->values[q] = q + step / 8.0;
    o->values[BCT_OUT_DENT_DEPTH] = deepest;
    o->n_skin = SYN_SKIN_N;
    o->skin = skin;
}

int syn_append_outcome(bct_record *r, int step, int nsteps, bct_error *err)
{
    bct_cavity c;
    bct_outcome o;
    syn_cavity(step, nsteps, &c);
    int with = step % SYN_OUTCOME_EVERY == 0;
    if (with)
        syn_outcome(step, &o);
    bct_grid ge = { .layout = BCT_GRID_LATTICE, .nx = SYN_NX, .ny = SYN_NY, .nz = SYN_NZ,
                    .quantity = "strain_energy", .unit = "1", .max_value = 100.0 + step,
                    .values = syn_strain_lattice(step), .outcome = with ? &o : NULL };
    const double wall[3] = { 0.25, 0.125, 0.5 };
    int rc = bct_record_append(r, step, step * SYN_DT, &c, &ge, NULL, wall, err);
    free(ge.values);
    if (with)
        free((float *)o.skin);
    bct_record_cavity_free(&c);
    return rc;
}

int syn_write_outcome(const char *path, int nsteps, bct_error *err)
{
    bct_record_meta m;
    syn_meta(&m);
    m.plugins[BCT_ROLE_MECHANICS] = "neohookean";
    return syn_write_with(path, nsteps, &m, syn_append_outcome, err);
}
