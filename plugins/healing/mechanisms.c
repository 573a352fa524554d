/* mechanisms.c - the candidate mechanisms of mechanisms.h: reading their
 * keys, the proliferation factor of a step, the seroma floor and the
 * contraction rule. */
#include "mechanisms.h"

#include <math.h>

#include "cavity.h"

int ca_mech_read(ca_mech *m, const bct_domain *dom, bct_params *p, bct_error *err)
{
    m->dt_days = dom->dt_days;
    m->dom = *dom;
    m->dom.run_id = NULL; /* not kept: only the seroma keys are read */
    if (bct_params_double(p, "t_lag_days", 0, 0, 1e4, &m->t_lag_days, err) ||
        bct_params_double(p, "tau_days", 0, 0, 1e6, &m->tau_days, err) ||
        bct_params_double(p, "rt_factor", 1, 0, 1, &m->rt_factor, err) ||
        bct_params_double(p, "rt_start_days", 0, 0, 1e4, &m->rt_start_days, err) ||
        bct_params_double(p, "rt_end_days", 0, 0, 1e4, &m->rt_end_days, err) ||
        bct_params_double(p, "contraction_mm_per_day", 0, 0, 100, &m->contraction_mm_per_day, err) ||
        bct_params_double(p, "t_c_days", 14, 0, 1e4, &m->t_c_days, err) ||
        bct_params_double(p, "seroma_mm3", 0, 0, 1e9, &m->seroma_mm3, err))
        return -1;
    if (m->rt_end_days < m->rt_start_days)
        return bct_error_set(err, "[%s] rt_end_days = %g is before rt_start_days = %g", p->section,
                             m->rt_end_days, m->rt_start_days);
    if (m->tau_days > 0 && m->tau_days < 1e-3)
        return bct_error_set(err, "[%s] tau_days = %g: use 0 (off) or >= 0.001", p->section, m->tau_days);
    return 0;
}

int ca_mech_modifies_rates(const ca_mech *m)
{
    return m->t_lag_days > 0 || m->tau_days > 0 || m->rt_factor != 1;
}

/* Time of a step is its start, t = step*dt: a lag of 3 days with dt = 0.5
 * withholds proliferation from the first 6 steps. */
double ca_mech_rate_factor(const ca_mech *m, long step)
{
    double t = (double)step * m->dt_days, f = 1;
    if (m->t_lag_days > 0 && t < m->t_lag_days)
        return 0;
    if (m->tau_days > 0)
        f *= exp(-t / m->tau_days);
    if (m->rt_factor != 1 && t >= m->rt_start_days && t < m->rt_end_days)
        f *= m->rt_factor;
    return f;
}

/* Two floors: the fixed seroma_mm3 of the candidate mechanism, and the
 * run's seroma ([domain] seroma_*), which holds a resorbing fraction of the
 * initial wound: the CA heals only into the space the fluid gives up. */
int ca_mech_halted(const ca_mech *m, long step, size_t n_cav, size_t n_wound, double vs)
{
    double v = (double)n_cav * vs;
    if (m->seroma_mm3 > 0 && v <= m->seroma_mm3)
        return 1;
    double f = bct_seroma_fraction(&m->dom, (double)step * m->dt_days);
    return f > 0 && n_cav > 0 && v <= f * (double)n_wound * vs;
}

static int has_cell_neighbour(const bct_hcp *h, const unsigned char *u, size_t s)
{
    int i, j, k;
    size_t nb[BCT_HCP_NB];
    bct_hcp_ijk(h, s, &i, &j, &k);
    int n = bct_hcp_neighbors(h, i, j, k, nb);
    for (int q = 0; q < n; q++)
        if (u[nb[q]])
            return 1;
    return 0;
}

size_t ca_mech_contract(const ca_mech *m, long step, const bct_hcp *h, unsigned char *u,
                        const size_t *cav, size_t n_cav, size_t *scratch, gsl_rng *rng)
{
    if (!(m->contraction_mm_per_day > 0) || (double)step * m->dt_days < m->t_c_days)
        return 0;
    /* the wall moves v*dt per step; one site layer is 2r thick */
    double q = m->contraction_mm_per_day * m->dt_days / (2.0 * h->r);
    if (q > 1)
        q = 1;
    size_t nb = 0, filled = 0;
    for (size_t w = 0; w < n_cav; w++)
        if (has_cell_neighbour(h, u, cav[w]))
            scratch[nb++] = cav[w];
    for (size_t w = 0; w < nb; w++)
        if (gsl_rng_uniform(rng) < q)
            u[scratch[w]] = 1, filled++;
    return filled;
}
