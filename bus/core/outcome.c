/* outcome.c - the names and units of the healed-breast outcome quantities
 * (bct_plugin.h, BCT_OUT_*): the record's dataset names, bct info's labels. */
#include "bct_plugin.h"

const char *const bct_outcome_names[BCT_OUTCOME_N] = {
    "seroma_volume_mm3", "seroma_pressure_Pa", "cavity_volume_mm3", "scar_volume_mm3",
    "skin_distance_mean_mm", "dent_depth_mm", "dent_area_cm2", "volume_deficit_cm3",
    "nipple_dx_mm", "nipple_dy_mm", "nipple_dz_mm", "bra_mm", "pbra", "plbc", "punr",
};

const char *const bct_outcome_units[BCT_OUTCOME_N] = {
    "mm^3", "Pa", "mm^3", "mm^3", "mm", "mm", "cm^2", "cm^3", "mm", "mm", "mm", "mm", "1", "1", "1",
};
