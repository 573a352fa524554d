/* schedule.h - the coupling schemes of DESIGN section 4 as one pure function,
 * shared by bct-scheduler (over the bus) and the in-process runner, so both
 * step the models in exactly the same order with exactly the same inputs. */
#ifndef BCT_SCHEDULE_H
#define BCT_SCHEDULE_H

#include <stdint.h>

#include "config.h"

typedef struct bct_schedule {
    int32_t step;
    double  t_days;             /* simulated time at the end of the step */
    int32_t roles;              /* bit (1 << role) for every role computing */
    int32_t strain_step;        /* input step healing consumes, -1 = none */
    int32_t tgf_step;
    int32_t cavity_step;        /* input step mechanics and tgf consume */
} bct_schedule;

/* Step 0 is the initial state: healing lays out the wound, the others answer
 * cavity(0). For n >= 1, sequential (Gauss-Seidel): mechanics/tgf read
 * cavity(n-1), healing reads strain and tgf of n; parallel (Jacobi):
 * everyone reads n-1. Multirate: a role with every = k computes when
 * n % k == 0 and consumers read its latest output at or before that step. */
void bct_schedule_step(const bct_config *c, int32_t n, bct_schedule *s);

/* Why the run ends after step n ("" when it goes on); returns 1 if it ends. */
int bct_schedule_ends(const bct_config *c, int32_t n, int closed, char *why, size_t size);

#endif
