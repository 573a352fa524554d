/* schedule.c - which roles compute in step n and which inputs they read. */
#include "schedule.h"

#include <stdio.h>
#include <string.h>

static int32_t last_step_of(const bct_config *c, int r, int32_t upto)
{
    if (!c->role[r].present)
        return -1;
    return upto - upto % (int32_t)c->role[r].every;
}

void bct_schedule_step(const bct_config *c, int32_t n, bct_schedule *s)
{
    memset(s, 0, sizeof *s);
    s->step = n;
    s->t_days = n * c->domain.dt_days;
    for (int r = 0; r < BCT_NROLES; r++)
        if (c->role[r].present && (n == 0 || n % c->role[r].every == 0))
            s->roles |= 1 << r;
    if (n == 0) {
        s->cavity_step = 0;
        s->strain_step = s->tgf_step = -1;
        return;
    }
    s->cavity_step = n - 1;
    int32_t upto = c->scheme == BCT_SCHEME_SEQUENTIAL ? n : n - 1;
    s->strain_step = last_step_of(c, BCT_ROLE_MECHANICS, upto);
    s->tgf_step = last_step_of(c, BCT_ROLE_TGF, upto);
}

int bct_schedule_ends(const bct_config *c, int32_t n, int closed, char *why, size_t size)
{
    double t = n * c->domain.dt_days;
    why[0] = 0;
    /* With end_on_mechanics the run ends on a step where mechanics computes,
     * so the healed breast's outcome is that of the closed cavity; the
     * closure stays (a closed cavity does not reopen), hence no state. */
    const bct_role_cfg *m = &c->role[BCT_ROLE_MECHANICS];
    int wait = closed && c->end_on_mechanics && m->present && n % m->every != 0;
    if (closed && !wait && c->end_on_mechanics)
        snprintf(why, size, "cavity closed; ended on the mechanics step %d (%.1f days)", n, t);
    else if (closed && !wait)
        snprintf(why, size, "cavity closed at step %d (%.1f days)", n, t);
    else if (c->max_steps > 0 && n >= c->max_steps)
        snprintf(why, size, "max_steps = %ld reached (%.1f days)", c->max_steps, t);
    else if (c->max_days > 0 && t >= c->max_days)
        snprintf(why, size, "max_days = %g reached at step %d", c->max_days, n);
    return why[0] != 0;
}
