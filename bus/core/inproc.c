/* inproc.c - the coupled stepping of a run, all plugins in this process. */
#include "inproc.h"
#include "output_check.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "digest.h"
#include "output.h"
#include "plugin_load.h"

struct bct_inproc {
    const bct_config *cfg;
    bct_loaded_plugin lp[BCT_NROLES];
    void *self[BCT_NROLES];
    bct_output_copy out[BCT_NROLES][2];     /* the last two outputs of each role */
    int32_t next;
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec / 1e9;
}

/* Keeps a copy of out as the newest output of role r at step n, in the
 * slot of the older of the two. */
static int keep(bct_inproc *ip, int r, int32_t n, const bct_outputs *out, bct_error *err)
{
    bct_output_copy *slot = ip->out[r][0].step <= ip->out[r][1].step ? &ip->out[r][0] : &ip->out[r][1];
    if (bct_output_copy_set(slot, n, r == BCT_ROLE_HEALING, out))
        return bct_error_set(err, "%s: out of memory keeping the output of step %d", bct_role_names[r], n);
    return 0;
}

static const bct_output_copy *find(const bct_inproc *ip, int r, int32_t step)
{
    for (int s = 0; s < 2; s++)
        if (step >= 0 && ip->out[r][s].step == step)
            return &ip->out[r][s];
    return NULL;
}

bct_inproc *bct_inproc_create(const bct_config *c, bct_error *err)
{
    bct_inproc *ip = calloc(1, sizeof *ip);
    ip->cfg = c;
    for (int r = 0; r < BCT_NROLES; r++) {
        bct_output_copy_init(&ip->out[r][0]);
        bct_output_copy_init(&ip->out[r][1]);
    }
    for (int r = 0; r < BCT_NROLES; r++) {
        if (!c->role[r].present)
            continue;
        if (bct_plugin_open(c->role[r].plugin, bct_role_names[r], &ip->lp[r], err))
            goto fail;
        bct_params *p = bct_config_params(c, r);
        int rc = ip->lp[r].ops->create(&c->domain, p, &ip->self[r], err);
        if (!rc)
            rc = bct_params_check_unused(p, err);
        bct_params_destroy(p);
        if (rc)
            goto fail;
    }
    return ip;
fail:
    bct_inproc_destroy(ip);
    return NULL;
}

static int run_role(bct_inproc *ip, int r, const bct_schedule *s, bct_inproc_result *res, bct_error *err)
{
    bct_inputs in = {.step = s->step, .t_days = s->t_days, .dt_days = ip->cfg->domain.dt_days};
    const bct_output_copy *k;
    if (r == BCT_ROLE_HEALING) {
        if ((k = find(ip, BCT_ROLE_MECHANICS, s->strain_step)))
            in.strain = &k->grid;
        if ((k = find(ip, BCT_ROLE_TGF, s->tgf_step)))
            in.tgf = &k->grid;
    } else if ((k = find(ip, BCT_ROLE_HEALING, s->cavity_step))) {
        in.cavity = &k->cavity;
    }
    bct_outputs out;
    memset(&out, 0, sizeof out);
    double t0 = now_s();
    if (ip->lp[r].ops->step(ip->self[r], &in, &out, err) ||
        bct_output_check(ip->lp[r].ops, &ip->cfg->domain, r, s->step, &out, err))
        return -1;
    res->wall_s[r] = now_s() - t0;
    return keep(ip, r, s->step, &out, err);
}

int bct_inproc_step(bct_inproc *ip, bct_inproc_result *res, bct_error *err)
{
    /* The order that satisfies the schedule's data flow: at step 0 and in the
     * sequential scheme healing reads what mechanics/tgf make in the same
     * step (step 0: the reverse); in the parallel scheme only step n-1 data
     * is read, which the two kept outputs per role still hold. */
    static const int seq[] = {BCT_ROLE_MECHANICS, BCT_ROLE_TGF, BCT_ROLE_HEALING};
    static const int first[] = {BCT_ROLE_HEALING, BCT_ROLE_MECHANICS, BCT_ROLE_TGF};
    memset(res, 0, sizeof *res);
    bct_schedule_step(ip->cfg, ip->next, &res->sched);
    const int *order = ip->next == 0 ? first : seq;
    for (int o = 0; o < BCT_NROLES; o++) {
        int r = order[o];
        if ((res->sched.roles >> r) & 1)
            if (run_role(ip, r, &res->sched, res, err))
                return -1;
    }
    const bct_output_copy *cav = find(ip, BCT_ROLE_HEALING, ip->next);
    const bct_output_copy *st = find(ip, BCT_ROLE_MECHANICS, ip->next), *tg = find(ip, BCT_ROLE_TGF, ip->next);
    res->cavity = &cav->cavity;
    res->strain = st ? &st->grid : NULL;
    res->tgf = tg ? &tg->grid : NULL;
    res->cavity_digest = bct_cavity_digest(BCT_FNV_INIT, &cav->cavity);
    res->ended = bct_schedule_ends(ip->cfg, ip->next, cav->cavity.closed, res->why, sizeof res->why);
    ip->next++;
    return 0;
}

void bct_inproc_versions(const bct_inproc *ip, const char *versions[BCT_NROLES])
{
    for (int r = 0; r < BCT_NROLES; r++)
        versions[r] = ip->lp[r].ops ? ip->lp[r].ops->version : NULL;
}

void bct_inproc_destroy(bct_inproc *ip)
{
    if (!ip)
        return;
    for (int r = 0; r < BCT_NROLES; r++) {
        if (ip->self[r])
            ip->lp[r].ops->destroy(ip->self[r]);
        bct_plugin_close(&ip->lp[r]);
        bct_output_copy_clear(&ip->out[r][0]);
        bct_output_copy_clear(&ip->out[r][1]);
    }
    free(ip);
}
