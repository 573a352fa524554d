/* diagnose.c - fit the baseline and every candidate mechanism, score them
 * on held-out visits and an information criterion, name the cause
 * (diagnose.h). Outputs are in diagnose_out.c. */
#include "diagnose.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <glib.h>

/* Wall-clock seconds (GLib's monotonic clock). */
static double now_s(void)
{
    return (double)g_get_monotonic_time() / 1e6;
}

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A cost meter around one candidate's work (search, re-run): wall, CPU
 * (all threads: the FE solver's OpenMP included) and model runs. */
typedef struct cost_mark {
    double wall, cpu;
    long runs;
} cost_mark;

static cost_mark cost_start(void)
{
    return (cost_mark){now_s(), cpu_s(), fit_model_runs()};
}

static void cost_add(diag_score *s, cost_mark m)
{
    s->seconds += now_s() - m.wall;
    s->cpu_seconds += cpu_s() - m.cpu;
    s->runs += fit_model_runs() - m.runs;
}

/* Progress and the cost of cause c on stderr, as each finishes. */
static void cost_print(const diag_score *s, int c, const char *what)
{
    fprintf(stderr, "diagnose: %-12s %s: %ld model runs (%d ensembles), %.1f s wall, %.1f s CPU\n", cause_name[c],
            what, s->runs, s->r.evaluations, s->seconds, s->cpu_seconds);
}

/* Which causes apply to these data and this config. */
static int applies(const diag_report *rep, const diag_opts *o, int c)
{
    if (o->candidates && !(o->candidates >> c & 1))
        return 0;
    if (c == CAUSE_STRAIN)
        return rep->p.has_strain;
    if (c == CAUSE_RADIOTHERAPY)
        return rep->p.rt_end_days > rep->p.rt_start_days;
    if (!fit_cause_fits_from_surgery(&rep->p, c))
        return 0;
    if (c == CAUSE_US_BIAS)
        return rep->p.use[OBS_VOLUME];
    return 1;
}

/* AICc with the noise estimated by each model for itself (fit_nll): the
 * parameters are dt, the cause's and the noise scale. Undefined (NaN)
 * when the data cannot pay for them. */
static double aicc(const fit_problem *p, const fit_result *r)
{
    int g, n = r->nres;
    double nll = fit_nll(p, r, &g);
    int k = r->k + g;
    return n - k - 1 > 0 ? nll + 2 * k + 2.0 * k * (k + 1) / (n - k - 1) : NAN;
}

typedef struct heldout_acc {
    double sum2[OBS_N], max[OBS_N], z2;
    int n[OBS_N], nz;
} heldout_acc;

static void acc_add(heldout_acc *a, const fit_problem *p, const fit_result *r, size_t i)
{
    const bct_data *d = p->d;
    for (int q = 0; q < OBS_N; q++) {
        if (!fit_counts(p, i, q))
            continue;
        double e = d->y[i][q] - fit_predict(p, r, i, q);
        a->sum2[q] += e * e, a->n[q]++;
        a->max[q] = fabs(e) > a->max[q] ? fabs(e) : a->max[q];
        a->z2 += pow(e / fit_sigma_total(p, r, i, q), 2), a->nz++;
    }
}

static void acc_store(const heldout_acc *a, diag_score *s)
{
    for (int q = 0; q < OBS_N; q++) {
        s->heldout_rmse[q] = a->n[q] ? sqrt(a->sum2[q] / a->n[q]) : NAN;
        s->heldout_max[q] = a->n[q] ? a->max[q] : NAN;
    }
    s->heldout_z = a->nz ? sqrt(a->z2 / a->nz) : NAN;
    s->n_heldout = a->nz;
}

/* The main column's held-out RMSE from each seed's run alone: its spread. */
static double seed_spread(const diag_report *rep, const fit_result *r, const unsigned char *held)
{
    const bct_data *d = rep->d;
    int S = r->curve.seeds, q = rep->main_obs;
    double m = 0, m2 = 0;
    for (int k = 0; k < S; k++) {
        double sum = 0;
        int n = 0;
        for (size_t i = 0; i < d->n; i++)
            if (held[i] && !isnan(d->y[i][q]))
                sum += pow(d->y[i][q] - fit_predict_seed(&rep->p, r, i, q, k), 2), n++;
        double e = n ? sqrt(sum / n) : 0;
        m += e / S, m2 += e * e / S;
    }
    return S > 1 ? sqrt(fmax(0, m2 - m * m) * S / (S - 1)) : 0;
}

/* Cause c fitted from scratch on the visits of mask only: the noise
 * estimated on the fold's baseline, then the cause's whole search (its
 * grid, golden steps and fixed-day passes placed by these visits alone).
 * A pair (with: its dominant cause, else CAUSE_NONE) refits the dominant
 * cause in the fold first and searches c beside the fold's estimate, as
 * diag_pairs does on all visits. *q is the fold's problem (its weights),
 * *out the fold's result; the caller frees out. Costs one diagnosis of
 * cause c (and of with). */
static int fold_fit(const diag_report *rep, int c, int with, unsigned char *mask, fit_problem *q, fit_result *out,
                    bct_error *err)
{
    *q = rep->p; /* shares the data and setup; its own weights and mask */
    q->train = mask, q->validate_seeds = 0;
    fit_result b;
    if (fit_cause(q, CAUSE_NONE, NULL, &b, err))
        return -1;
    fit_estimate_noise(q, &b);
    if (c == CAUSE_NONE) {
        *out = b;
        return 0;
    }
    if (with != CAUSE_NONE) {
        fit_result a;
        int rc = fit_cause(q, with, &b, &a, err);
        fit_result_free(&b);
        if (rc)
            return -1;
        b = a;
        q->with_cause = with, q->with_x = a.theta_model;
    }
    int rc = fit_cause(q, c, &b, out, err);
    fit_result_free(&b);
    return rc;
}

/* Strict leave-one-out of cause c (beside with, a pair's dominant cause,
 * or CAUSE_NONE): every fitted number refitted without the left-out visit
 * (fold_fit), which is scored with the fold's own weights. */
static int strict_loo(diag_report *rep, int c, int with, heldout_acc *a, unsigned char *held, unsigned char *mask,
                      bct_error *err)
{
    const bct_data *d = rep->d;
    for (size_t j = rep->p.first; j < d->n; j++) {
        if (!rep->p.train[j])
            continue;
        memcpy(mask, rep->p.train, d->n);
        mask[j] = 0;
        fit_problem q;
        fit_result r;
        if (fold_fit(rep, c, with, mask, &q, &r, err))
            return -1;
        acc_add(a, &q, &r, j);
        held[j] = 1;
        fit_result_free(&r);
    }
    return 0;
}

/* Held-out scores of s (a cause's, or a pair's: with its dominant cause,
 * else CAUSE_NONE): the visits after `until`, or leave-one-out. */
static int score_heldout(diag_report *rep, diag_score *s, int with, bct_error *err)
{
    int c = s->r.cause;
    const bct_data *d = rep->d;
    heldout_acc a = {0};
    unsigned char *held = calloc(d->n, 1), *mask = malloc(d->n);
    if (!held || !mask) {
        free(held), free(mask);
        return bct_error_set(err, "diagnose: out of memory");
    }
    if (!isnan(rep->until)) {
        for (size_t i = rep->p.first; i < d->n; i++)
            if ((held[i] = d->day[i] > rep->until))
                acc_add(&a, &rep->p, &s->r, i);
        s->heldout_rmse_sd = seed_spread(rep, &s->r, held);
    } else if (rep->strict_loo) {
        if (strict_loo(rep, c, with, &a, held, mask, err)) {
            free(held), free(mask);
            return -1;
        }
        s->heldout_rmse_sd = seed_spread(rep, &s->r, held);
    } else {
        for (size_t j = rep->p.first; j < d->n; j++) {
            if (!rep->p.train[j])
                continue;
            memcpy(mask, rep->p.train, d->n);
            mask[j] = 0;
            fit_result loo; /* shares s->r's tried curves */
            fit_refit_all(&rep->p, mask, &s->r, &loo);
            acc_add(&a, &rep->p, &loo, j);
            held[j] = 1;
        }
        s->heldout_rmse_sd = seed_spread(rep, &s->r, held);
    }
    acc_store(&a, s);
    free(held), free(mask);
    return 0;
}

static void residual_pattern(diag_report *rep)
{
    const fit_problem *p = &rep->p;
    const fit_result *b = &rep->s[CAUSE_NONE].r;
    const bct_data *d = rep->d;
    diag_pattern *pt = &rep->pattern;
    int q = rep->main_obs, last = 0;
    double st = 0, sz = 0, stt = 0, stz = 0, n = 0, aniso = 0, na = 0;
    memset(pt, 0, sizeof *pt);
    for (size_t i = p->first; i < d->n; i++) {
        if (isnan(d->y[i][q]))
            continue;
        double z = (d->y[i][q] - fit_predict(p, b, i, q)) / fit_sigma_total(p, b, i, q), t = d->day[i];
        int sg = z >= 0 ? 1 : -1;
        pt->sign_runs += sg != last, last = sg, pt->n_resid++;
        st += t, sz += z, stt += t * t, stz += t * z, n++;
        if (p->use[OBS_DZ] && !isnan(d->y[i][OBS_DX]) && !isnan(d->y[i][OBS_DY]) && !isnan(d->y[i][OBS_DZ])) {
            double e[3];
            for (int a = 0; a < 3; a++)
                e[a] = d->y[i][OBS_DX + a] - fit_predict(p, b, i, OBS_DX + a);
            aniso += e[2] - (e[0] + e[1]) / 2, na++;
        }
    }
    double den = n * stt - st * st;
    pt->trend_per_day = den > 0 ? (n * stz - st * sz) / den : 0;
    pt->anisotropy_mm = na ? aniso / na : 0;
    for (size_t i = 0; i < d->n; i++)
        if (!isnan(d->y[i][OBS_CX]))
            last = (int)i;
    for (int a = 0; a < 3; a++)
        pt->centroid_drift_mm[a] = p->use[OBS_CX + a] ? d->y[last][OBS_CX + a] - fit_predict(p, b, (size_t)last, OBS_CX + a) : 0;
}

/* Why cause c, best by AICc beyond the margin, is still not named (NULL:
 * it is). Held-out errors NaN (nothing held out): AICc alone. Found on
 * null data from other model families: `decay` named with its held-out
 * RMSE worse than the baseline's (the old rule compared standardised
 * residuals only, whose sigma includes the candidate's own seed spread). */
static const char *why_not(const diag_report *rep, int c)
{
    const diag_score *s = &rep->s[c], *b = &rep->s[CAUSE_NONE];
    int q = rep->main_obs;
    if (s->heldout_rmse[q] >= b->heldout_rmse[q] || s->heldout_z >= b->heldout_z)
        return "its held-out error is not below the baseline's";
    if (!(s->prof.delta_weakest > 3.84))
        return "its profile does not exclude the weakest effect tried (Delta chi^2 <= 3.84)";
    /* An evidence ratio of 9 against all the others together (a choice:
     * Akaike weight 0.9). Below it several causes describe the data alike:
     * the analytic bi-exponential law with nothing hidden, diagnosed from
     * four diameter visits at 3% noise, gave decay 0.73 and radiotherapy
     * 0.23, both "a slower late phase" than the CA's own curve: a
     * model-form difference that bct cannot tell from a mechanism. */
    if (!(s->weight >= 0.9))
        return "the data do not single it out (Akaike weight below 0.9): "
               "the causes with weight in the table describe these data alike";
    return NULL;
}

/* A candidate whose best parameter is the weakest effect its search tries
 * (lag 0.3 steps, seroma 0.3% of V0, tau 20 x the closure time, rt_factor
 * 0.98, ...) is not named, whatever its AICc: the data ask for less of it
 * than the least we try, no sign of the cause; a small misfit of the
 * baseline's curve shape then buys a few AICc. Data of the level-set model
 * with nothing hidden, diagnosed with the CA, named seroma at 0.3% of V0
 * (fit_cross_ls2ca). The strongest end stays nameable: the effect is there,
 * and stronger than the range. The best of the others is considered
 * instead; rep->weakest records the one passed over. */
static void select_cause(diag_report *rep, double min_delta)
{
    double best = INFINITY, base = rep->s[CAUSE_NONE].aicc, wsum = 0, best_any = INFINITY;
    int arg = CAUSE_NONE;
    rep->weakest = CAUSE_NONE;
    for (int c = 0; c < CAUSE_N; c++) {
        if (!rep->s[c].tried || !(rep->s[c].aicc < best_any))
            continue;
        best_any = rep->s[c].aicc;
        rep->weakest = rep->s[c].r.weakest ? c : CAUSE_NONE;
    }
    for (int c = 0; c < CAUSE_N; c++)
        if (rep->s[c].tried && !rep->s[c].r.weakest && rep->s[c].aicc < best)
            best = rep->s[c].aicc, arg = c;
    for (int c = 0; c < CAUSE_N; c++)
        if (rep->s[c].tried && !isnan(rep->s[c].aicc))
            wsum += rep->s[c].weight = exp(-(rep->s[c].aicc - best) / 2);
    for (int c = 0; c < CAUSE_N; c++)
        rep->s[c].weight = wsum > 0 && !isnan(rep->s[c].aicc) ? rep->s[c].weight / wsum : NAN;
    if (isnan(base)) { /* too few visits even for the baseline's criterion: cannot decide */
        rep->selected = CAUSE_NONE, rep->confidence = NAN, rep->delta_ic = NAN;
        return;
    }
    rep->delta_ic = base - best;
    rep->selected = arg != CAUSE_NONE && rep->delta_ic > min_delta ? arg : CAUSE_NONE;
    rep->why_none = rep->selected == CAUSE_NONE ? NULL : why_not(rep, arg);
    rep->refused = rep->why_none ? arg : CAUSE_NONE;
    if (rep->why_none)
        rep->selected = CAUSE_NONE;
    rep->confidence = rep->s[rep->selected].weight;
}

/* ---- two effects at once: a pair (the dominant cause and a second one) ---- */

/* Cause c can be a pair's dominant cause: a mechanism (us_bias is the
 * measurement's scale, fitted in closed form without a model run),
 * searched, with a defined AICc, and not at the weakest effect tried. */
static int pairable(const diag_report *rep, int c)
{
    const diag_score *s = &rep->s[c];
    return c != CAUSE_NONE && c != CAUSE_US_BIAS && s->tried && !s->r.weakest && !isnan(s->aicc);
}

/* The dominant cause of a pair: the best pairable cause by AICc, when its
 * AICc is below the baseline's by the margin (named, or refused by a
 * rule). Not "every cause whose chi^2 drops": one more parameter nearly
 * always lowers chi^2, and the pairs would then be searched on every null
 * series (one search per mechanism; on the coupled model minutes each).
 * Not "below the baseline" either: that tried the pairs on null series
 * whose best cause fell short of the margin, for no pair named in any
 * measured case (README, two effects at once); the cost is that two
 * effects each too weak to pass alone are not tried together.
 * CAUSE_NONE: no pair is tried. */
static int pair_dominant(const diag_report *rep, double min_delta)
{
    int a = CAUSE_NONE;
    for (int c = 1; c < CAUSE_N; c++)
        if (pairable(rep, c) && (a == CAUSE_NONE || rep->s[c].aicc < rep->s[a].aicc))
            a = c;
    return a != CAUSE_NONE && rep->s[CAUSE_NONE].aicc - rep->s[a].aicc > min_delta ? a : CAUSE_NONE;
}

/* Cause c searched beside the dominant cause a held at its estimate (the
 * same grid + golden search as a single cause, one more parameter counted)
 * and re-run on the fresh seed set. Every other mechanism is a second
 * cause, also one whose search alone ended at its weakest effect: beside
 * a seroma's floor the CA's lag alone fits worse than none (the floor
 * holds the late visits the lag would delay; measured, README), so the
 * second effect is often invisible alone. 1: its model failed (said so,
 * left out). */
static int fit_pair(diag_report *rep, const fit_problem *search, int a, int c, diag_score *out, bct_error *err)
{
    fit_problem q = *search;
    q.with_cause = a, q.with_x = rep->s[a].r.theta_model;
    memset(out, 0, sizeof *out);
    cost_mark m = cost_start();
    if (fit_cause(&q, c, &rep->s[a].r, &out->r, err) ||
        (rep->p.validate_seeds > 0 && fit_validate(&rep->p, &out->r, err))) {
        fprintf(stderr, "diagnose: %s+%s FAILED, left out: %s\n", cause_name[a], cause_name[c], err->msg);
        err->msg[0] = 0, err->code = 0;
        return 1;
    }
    cost_add(out, m);
    out->tried = 1;
    out->aicc = aicc(&rep->p, &out->r);
    fprintf(stderr, "diagnose: %s+%s searched and re-run: %ld model runs (%d ensembles), %.1f s wall, AICc %.2f\n",
            cause_name[a], cause_name[c], out->runs, out->r.evaluations, out->seconds, out->aicc);
    return 0;
}

/* The pair's scores like a single cause's: its second cause's profile (a
 * held), then the held-out error. Leave-one-out refits both parameters:
 * over the second cause's search beside a and a's own search (a cross
 * through the estimate); strict: both searches rerun in every fold. */
static int score_pair(diag_report *rep, bct_error *err)
{
    diag_score *s = &rep->pair;
    fit_profile_param(&rep->p, &s->r, &s->prof); /* before the cross is merged: tried_x are c's */
    if (fit_result_add_tried(&s->r, &rep->s[s->r.with_cause].r))
        return bct_error_set(err, "diagnose: out of memory");
    return score_heldout(rep, s, s->r.with_cause, err);
}

/* Fits every pair of the dominant cause (pair_dominant) and another
 * mechanism that applies, keeps the best by AICc in rep->pair and scores
 * it. The cost is one search per other mechanism (reported per pair). */
static int diag_pairs(diag_report *rep, const diag_opts *o, const fit_problem *search, double min_delta,
                      bct_error *err)
{
    int a = pair_dominant(rep, min_delta);
    for (int c = 1; a != CAUSE_NONE && c < CAUSE_N; c++) {
        if (c == a || c == CAUSE_US_BIAS || !applies(rep, o, c) || rep->s[c].failed[0])
            continue;
        diag_score s;
        if (fit_pair(rep, search, a, c, &s, err))
            continue;
        rep->pairs_tried++;
        rep->pair.runs += s.runs, rep->pair.seconds += s.seconds, rep->pair.cpu_seconds += s.cpu_seconds;
        s.runs = rep->pair.runs, s.seconds = rep->pair.seconds, s.cpu_seconds = rep->pair.cpu_seconds;
        if (!rep->pair.tried || s.aicc < rep->pair.aicc) {
            fit_result_free(&rep->pair.r);
            rep->pair = s; /* its cost: every pair's */
        } else {
            fit_result_free(&s.r);
        }
    }
    return rep->pair.tried ? score_pair(rep, err) : 0;
}

/* Why the pair is not named (NULL: it is). The single causes' rules, with
 * the dominant cause alone as the model it extends: it must beat that
 * cause's AICc by the margin (its extra parameter earned) and the
 * baseline's; predict the held-out visits better than the baseline and
 * not worse than the dominant cause alone; its second cause's profile must
 * exclude the weakest effect tried (the dominant one held); and its Akaike
 * weight among the baseline, the single causes and the pair must reach
 * 0.9. */
static const char *why_not_pair(const diag_report *rep, double min_delta)
{
    const diag_score *s = &rep->pair, *b = &rep->s[CAUSE_NONE], *a = &rep->s[s->r.with_cause];
    int q = rep->main_obs;
    if (isnan(s->aicc))
        return "the fitted visits cannot pay for its three parameters (AICc needs n > k + 1)";
    if (!(a->aicc - s->aicc > min_delta))
        return "it does not beat its dominant cause alone by the AICc margin (its second parameter is not earned)";
    if (!(b->aicc - s->aicc > min_delta))
        return "it does not beat the baseline by the AICc margin";
    if (s->r.weakest)
        return "its second cause is at the weakest effect tried";
    if (s->heldout_rmse[q] >= b->heldout_rmse[q] || s->heldout_z >= b->heldout_z)
        return "its held-out error is not below the baseline's";
    if (s->heldout_rmse[q] > a->heldout_rmse[q])
        return "its held-out error is above its dominant cause's alone";
    if (!(s->prof.delta_weakest > 3.84))
        return "its second cause's profile does not exclude the weakest effect tried (Delta chi^2 <= 3.84)";
    if (!(s->weight >= 0.9))
        return "the data do not single it out (Akaike weight below 0.9)";
    return NULL;
}

/* The pair's Akaike weight among the baseline, the single causes and the
 * pair (the single causes' own weights stay among themselves: a pair that
 * is not named changes nothing of step 5's answer), then whether it is the
 * answer. */
static void select_pair(diag_report *rep, double min_delta)
{
    diag_score *p = &rep->pair;
    if (!p->tried)
        return;
    double best = p->aicc, wsum = 0;
    for (int c = 0; c < CAUSE_N; c++)
        if (rep->s[c].tried && rep->s[c].aicc < best)
            best = rep->s[c].aicc;
    for (int c = 0; c < CAUSE_N; c++)
        if (rep->s[c].tried && !isnan(rep->s[c].aicc))
            wsum += exp(-(rep->s[c].aicc - best) / 2);
    p->weight = isnan(p->aicc) ? NAN : exp(-(p->aicc - best) / 2) / (wsum + exp(-(p->aicc - best) / 2));
    snprintf(rep->pair_name, sizeof rep->pair_name, "%s+%s", cause_name[p->r.with_cause], cause_name[p->r.cause]);
    rep->pair_why_not = isnan(rep->s[CAUSE_NONE].aicc) ? "the baseline's AICc is undefined"
                                                       : why_not_pair(rep, min_delta);
    if (rep->pair_why_not)
        return;
    rep->pair_named = 1;
    rep->selected = p->r.with_cause;
    rep->confidence = p->weight;
    rep->delta_ic = rep->s[CAUSE_NONE].aicc - p->aicc;
    rep->why_none = NULL, rep->refused = CAUSE_NONE; /* the dominant cause's own refusal: the pair answers it */
}

const diag_score *diag_answer(const diag_report *rep)
{
    return rep->pair_named ? &rep->pair : &rep->s[rep->selected];
}

const char *diag_answer_name(const diag_report *rep)
{
    return rep->pair_named ? rep->pair_name : cause_name[rep->selected];
}

/* The fresh-seed validation (fit_validate) of the candidates, best search
 * AICc first. A candidate whose search AICc (biased low: the best of ~12
 * ensembles) is worse than the best validated one, baseline included, by
 * more than VALIDATE_MARGIN cannot win and keeps its search ensemble: on a
 * series with a clear cause that skips most of the 16-seed re-runs (40% of
 * a candidate's cost). The margin is five times the selection margin; seed
 * sets alone move chi^2 by about +-4 (README). Undefined AICc: all. */
enum { VALIDATE_MARGIN = 20 };

static int validate_promising(diag_report *rep, bct_error *err)
{
    double best = aicc(&rep->p, &rep->s[CAUSE_NONE].r);
    for (;;) {
        int next = -1;
        for (int c = 1; c < CAUSE_N; c++)
            if (rep->s[c].tried && !rep->s[c].r.validated &&
                (next < 0 || aicc(&rep->p, &rep->s[c].r) < aicc(&rep->p, &rep->s[next].r)))
                next = c;
        if (next < 0)
            return 0;
        double a = aicc(&rep->p, &rep->s[next].r);
        if (a > best + VALIDATE_MARGIN)
            return 0; /* the rest are worse still */
        cost_mark m = cost_start();
        if (fit_validate(&rep->p, &rep->s[next].r, err))
            return -1;
        cost_add(&rep->s[next], m);
        cost_print(&rep->s[next], next, "searched and re-run on fresh seeds, in all");
        a = aicc(&rep->p, &rep->s[next].r);
        best = isnan(best) || a < best ? a : best;
    }
}

int diag_run(const diag_opts *o, diag_report *rep, bct_error *err)
{
    double t0 = now_s();
    memset(rep, 0, sizeof *rep);
    rep->until = o->until;
    if (!(rep->d = bct_data_read(o->data, err)) || fit_problem_init(&rep->p, rep->d, &o->setup, err))
        return -1;
    if (o->grid > 2)
        rep->p.grid = o->grid;
    if (o->refine > 0)
        rep->p.refine = o->refine;
    if (o->validate_seeds > 0)
        rep->p.validate_seeds = o->validate_seeds;
    rep->p.single_pass = o->single_pass;
    rep->strict_loo = o->strict_loo;
    rep->main_obs = rep->p.use[OBS_VOLUME] ? OBS_VOLUME : OBS_DX;
    if (fit_problem_train_until(&rep->p, o->until, err) || fit_model_info_get(&o->setup, &rep->model, err))
        return -1;
    if (rep->model.coupled)
        fprintf(stderr, "diagnose: coupled model: mechanics %s on a %.3g mm mesh (config: %.3g mm), solved every %ld "
                        "steps, tgf %s, healing %s\n", rep->model.mechanics, rep->model.voxel_mm,
                rep->model.config_voxel_mm, rep->model.every, rep->model.tgf[0] ? rep->model.tgf : "none",
                rep->model.healing);
    diag_score *b = &rep->s[CAUSE_NONE];
    cost_mark m = cost_start();
    if (fit_cause(&rep->p, CAUSE_NONE, NULL, &b->r, err))
        return -1;
    cost_add(b, m);
    cost_print(b, CAUSE_NONE, "fitted and re-run");
    /* The clock passes end within 3% when the data's timing is one the
     * model can make; a model whose day-valued keys (a seroma resorbing in
     * days) set the curve against the data's does not settle: said so. */
    if (!b->r.clock_free && b->r.clock > 0 && fabs(b->r.dt / b->r.clock - 1) > 0.03)
        fprintf(stderr, "diagnose: note: the baseline's clock did not settle: it ran at %.4g d/step and fits "
                        "%.4g (the model's day-valued keys, e.g. its seroma's resorption, set a timing the data do "
                        "not follow)\n", b->r.clock, b->r.dt);
    b->tried = 1;
    fit_estimate_noise(&rep->p, &b->r);
    fit_problem search = rep->p;
    search.validate_seeds = 0; /* validated below, the promising ones only */
    for (int c = 1; c < CAUSE_N; c++) {
        if (!applies(rep, o, c))
            continue;
        m = cost_start();
        if (fit_cause(&search, c, &b->r, &rep->s[c].r, err)) {
            /* A candidate's model can fail where the baseline's runs: in the
             * coupled model a long lag keeps the cavity open while the seroma
             * fluid resorbs, and the FE solve of the cavity pulled shut fails
             * (Newton). That candidate is left out, said so, and the others
             * are still diagnosed; a failing baseline stops the diagnosis. */
            cost_add(&rep->s[c], m);
            snprintf(rep->s[c].failed, sizeof rep->s[c].failed, "%s", err->msg);
            err->msg[0] = 0, err->code = 0;
            fprintf(stderr, "diagnose: %-12s FAILED, left out: %s\n", cause_name[c], rep->s[c].failed);
            continue;
        }
        cost_add(&rep->s[c], m);
        cost_print(&rep->s[c], c, "searched");
        if (rep->s[c].r.infeasible)
            fprintf(stderr, "diagnose: %-12s %d ensembles infeasible, searched over the rest: %s\n", cause_name[c],
                    rep->s[c].r.infeasible, rep->s[c].r.infeasible_msg);
        rep->s[c].tried = 1;
    }
    if (rep->p.validate_seeds > 0 && validate_promising(rep, err))
        return -1;
    for (int c = 0; c < CAUSE_N; c++)
        if (rep->s[c].tried) {
            rep->s[c].aicc = aicc(&rep->p, &rep->s[c].r);
            if (score_heldout(rep, &rep->s[c], CAUSE_NONE, err))
                return -1;
            if (c != CAUSE_NONE)
                fit_profile_param(&rep->p, &rep->s[c].r, &rep->s[c].prof);
        }
    residual_pattern(rep);
    double min_delta = o->min_delta > 0 ? o->min_delta : 4;
    select_cause(rep, min_delta);
    if (!o->no_pairs && diag_pairs(rep, o, &search, min_delta, err))
        return -1;
    select_pair(rep, min_delta);
    rep->seconds = now_s() - t0;
    return 0;
}

void diag_report_free(diag_report *rep)
{
    for (int c = 0; c < CAUSE_N; c++)
        fit_result_free(&rep->s[c].r);
    fit_result_free(&rep->pair.r);
    fit_problem_free(&rep->p);
    bct_data_destroy(rep->d);
    memset(rep, 0, sizeof *rep);
}
