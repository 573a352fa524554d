/* plot_outcome.h - bct-plot's pictures of the healed breast (the outcome the
 * mechanics reported, record group /outcome). */
#ifndef BCT_PLOT_OUTCOME_H
#define BCT_PLOT_OUTCOME_H

#include "record.h"

/* For the last outcome step of rd writes into dir: skin_distance.png,
 * contours.png, outcome.png (over all outcome steps) and skin_healed.ply;
 * adds the number of files written to *written. Existing files are refused
 * unless force. A record without an outcome writes nothing and returns 0;
 * -1 (message on stderr) on a read or write error. */
int plot_outcome(bct_record_reader *rd, const char *record_path, const char *dir, int force,
                 int *written);

#endif
