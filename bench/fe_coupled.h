/* fe_coupled.h - bench_fe's replay of a coupled run's mechanics (fe_coupled.c). */
#ifndef FE_COUPLED_H
#define FE_COUPLED_H

/* The mechanics plugin of config ini (with nov overrides "section.key=value")
 * fed the cavities of record h5 (a record of `bct run` of that config) at
 * its mechanics steps; prints per step wall, Newton and CG iterations,
 * multigrid setups, assembly and line search seconds, and the cavity
 * volume against the record's. Returns 0, or 1 (bad file, failed step). */
int fe_coupled_replay(const char *ini, const char *h5, const char *const *ov, int nov);

#endif
