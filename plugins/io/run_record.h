/* run_record.h - the record of a run, created from its config: what the
 * logger process and an in-process run both start with. */
#ifndef BCT_RUN_RECORD_H
#define BCT_RUN_RECORD_H

#include "config.h"
#include "record.h"

/* Creates path for the run c with id run_id; versions[r] is the plugin
 * version of role r (NULL = unknown); first[f] is the first step's grid of
 * field f (BCT_FIELD_STRAIN_ENERGY, BCT_FIELD_TGF; NULL = none), whose
 * unit before normalisation (unit_raw: the mechanics' J/m^3) the record
 * keeps for <f>_max and strain_max. Caller owns the record. */
bct_record *bct_run_record_create(const bct_config *c, const char *run_id,
                                  const char *const versions[BCT_NROLES], const char *path,
                                  int force, const bct_grid *const first[BCT_FIELDS], bct_error *err);

#endif
