/* diagnose_out.c - what bct diagnose writes: the JSON of issue 8, the
 * terminal report, the residual figure and the extended config. */
#include "diagnose.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cairo.h>
#include <glib.h>

#include "config.h"
#include "json_out.h"

/* What the data identify: each cause's 95% profile interval, one-sided or
 * flat ("not identifiable from these data"). */
static const char *identifiable(const fit_profile *pr)
{
    if (pr->bounded_lo && pr->bounded_hi)
        return "identified";
    if (pr->bounded_lo || pr->bounded_hi)
        return "one-sided";
    return "not identifiable from these data";
}

/* One candidate's, the baseline's or a pair's scores as a JSON object
 * (name: the cause, or "lag+seroma"). */
static void json_score(JsonBuilder *b, const diag_report *rep, const diag_score *s, const char *name)
{
    int q = rep->main_obs, c = s->r.cause;
    json_builder_begin_object(b);
    bct_json_string(b, "cause", name);
    bct_json_bool(b, "weakest_tried", s->r.weakest);
    json_builder_set_member_name(b, "params");
    json_builder_begin_object(b);
    bct_json_number(b, "dt_days", s->r.dt);
    bct_json_number(b, "dt_days_se", s->r.dt_se);
    if (rep->p.setup.from_surgery)
        bct_json_number(b, "v0_cm3", fit_initial_volume(&rep->p, &s->r)); /* the fitted volume at surgery */
    double th = fit_half_volume_days(&s->r);
    bct_json_number(b, "half_volume_days", th);
    bct_json_number(b, "half_volume_days_se", th * s->r.dt_se / s->r.dt);
    if (c != CAUSE_NONE) {
        const char *k = fit_cause_key(rep->p.setup.family, c, 1);
        char se[128];
        snprintf(se, sizeof se, "%s_se", k);
        bct_json_number(b, k, s->r.theta);
        bct_json_number(b, se, s->r.theta_se);
    }
    if (s->r.with_cause != CAUSE_NONE) /* a pair's dominant cause, held at its own estimate (its se: its row's) */
        bct_json_number(b, fit_cause_key(rep->p.setup.family, s->r.with_cause, 1), s->r.with_theta);
    json_builder_end_object(b);
    bct_json_number(b, "heldout_rmse", s->heldout_rmse[q]);
    bct_json_number(b, "heldout_max", s->heldout_max[q]);
    bct_json_number(b, "heldout_rmse_seed_sd", s->heldout_rmse_sd);
    bct_json_number(b, "heldout_z", s->heldout_z);
    bct_json_string(b, "unit", obs_unit[q]);
    bct_json_number(b, "chi2", s->r.chi2);
    bct_json_int(b, "n", s->r.nres);
    bct_json_int(b, "k", s->r.k);
    bct_json_number(b, "ic", s->aicc);
    bct_json_number(b, "weight", s->weight);
    bct_json_int(b, "ensembles", s->r.evaluations);
    bct_json_bool(b, "validated", s->r.validated);
    bct_json_number(b, "clock_days", s->r.clock); /* days per step its curve ran at */
    bct_json_bool(b, "clock_free", s->r.clock_free);
    bct_json_int(b, "infeasible_ensembles", s->r.infeasible); /* the model failed there: chi^2 = inf */
    if (s->r.infeasible)
        bct_json_string(b, "infeasible_error", s->r.infeasible_msg);
    json_builder_set_member_name(b, "cost");
    json_builder_begin_object(b);
    bct_json_number(b, "wall_s", s->seconds);
    bct_json_number(b, "cpu_s", s->cpu_seconds);
    bct_json_int(b, "model_runs", s->runs);
    json_builder_end_object(b);
    if (c != CAUSE_NONE) {
        json_builder_set_member_name(b, "profile");
        json_builder_begin_object(b);
        bct_json_number(b, "lo", s->prof.lo);
        bct_json_number(b, "hi", s->prof.hi);
        bct_json_bool(b, "bounded_lo", s->prof.bounded_lo);
        bct_json_bool(b, "bounded_hi", s->prof.bounded_hi);
        bct_json_number(b, "delta_chi2_weakest", s->prof.delta_weakest);
        bct_json_string(b, "identifiable", identifiable(&s->prof));
        json_builder_end_object(b);
    }
    json_builder_end_object(b);
}

/* Each visit: measured, baseline and extended model, fitted or held out. */
static void json_residuals(JsonBuilder *b, const diag_report *rep)
{
    int q = rep->main_obs;
    json_builder_set_member_name(b, "residuals");
    json_builder_begin_array(b);
    for (size_t i = 0; i < rep->d->n; i++) {
        json_builder_begin_object(b);
        bct_json_number(b, "day", rep->d->day[i]);
        bct_json_number(b, "measured", rep->d->y[i][q]);
        bct_json_number(b, "baseline", fit_predict(&rep->p, &rep->s[CAUSE_NONE].r, i, q));
        bct_json_number(b, "extended", fit_predict(&rep->p, &diag_answer(rep)->r, i, q));
        bct_json_bool(b, "fitted", rep->p.train[i]);
        json_builder_end_object(b);
    }
    json_builder_end_array(b);
}

static void json_pattern(JsonBuilder *b, const diag_pattern *p)
{
    json_builder_set_member_name(b, "pattern");
    json_builder_begin_object(b);
    bct_json_int(b, "sign_runs", p->sign_runs);
    bct_json_int(b, "n", p->n_resid);
    bct_json_number(b, "trend_z_per_day", p->trend_per_day);
    bct_json_number(b, "anisotropy_z_minus_xy_mm", p->anisotropy_mm);
    json_builder_set_member_name(b, "centroid_drift_mm");
    json_builder_begin_array(b);
    for (int a = 0; a < 3; a++)
        isfinite(p->centroid_drift_mm[a]) ? json_builder_add_double_value(b, p->centroid_drift_mm[a])
                                          : json_builder_add_null_value(b);
    json_builder_end_array(b);
    json_builder_end_object(b);
}

/* Two effects at once (top-level keys): the best pair fitted ("pair", null
 * when none was), how many were fitted, and why it was not named. */
static void json_pair(JsonBuilder *b, const diag_report *rep)
{
    json_builder_set_member_name(b, "pair");
    if (rep->pair.tried)
        json_score(b, rep, &rep->pair, rep->pair_name);
    else
        json_builder_add_null_value(b);
    bct_json_int(b, "pairs_tried", rep->pairs_tried);
    bct_json_string(b, "pair_not_named_because", rep->pair_why_not ? rep->pair_why_not : "");
}

/* What the selected extension gains over the baseline. */
static void json_gain(JsonBuilder *b, const diag_report *rep)
{
    const diag_score *base = &rep->s[CAUSE_NONE], *ext = diag_answer(rep);
    int q = rep->main_obs;
    json_builder_set_member_name(b, "gain");
    json_builder_begin_object(b);
    bct_json_number(b, "heldout_rmse_baseline", base->heldout_rmse[q]);
    bct_json_number(b, "heldout_rmse_extended", ext->heldout_rmse[q]);
    bct_json_number(b, "heldout_max_baseline", base->heldout_max[q]);
    bct_json_number(b, "heldout_max_extended", ext->heldout_max[q]);
    bct_json_number(b, "seed_sd_baseline", base->heldout_rmse_sd);
    bct_json_number(b, "seed_sd_extended", ext->heldout_rmse_sd);
    bct_json_number(b, "ic_baseline_minus_extended", base->aicc - ext->aicc);
    bct_json_string(b, "unit", obs_unit[q]);
    json_builder_end_object(b);
}

/* What was run: the coupled FE model (its mesh and period) or not. */
static void json_model(JsonBuilder *b, const fit_model_info *m)
{
    json_builder_set_member_name(b, "model");
    json_builder_begin_object(b);
    bct_json_bool(b, "coupled", m->coupled);
    bct_json_string(b, "healing", m->healing);
    bct_json_string(b, "tgf", m->tgf);
    bct_json_string(b, "mechanics", m->mechanics);
    bct_json_number(b, "mechanics_voxel_mm", m->voxel_mm);
    bct_json_number(b, "config_voxel_mm", m->config_voxel_mm);
    bct_json_int(b, "mechanics_every_steps", m->every);
    json_builder_end_object(b);
}

int diag_write_json(const diag_report *rep, const char *path, const char *extended, const char *png,
                    bct_error *err)
{
    JsonBuilder *b = json_builder_new();
    json_builder_begin_object(b);
    bct_json_string(b, "data", rep->d->file);
    bct_json_number(b, "until", rep->until);
    bct_json_string(b, "heldout", !isnan(rep->until) ? "after until"
                                  : rep->strict_loo    ? "leave-one-out, strict (every search rerun)"
                                                       : "leave-one-out");
    bct_json_string(b, "ic_name", "AICc");
    json_model(b, &rep->model);
    json_builder_set_member_name(b, "baseline");
    json_score(b, rep, &rep->s[CAUSE_NONE], cause_name[CAUSE_NONE]);
    json_residuals(b, rep);
    json_pattern(b, &rep->pattern);
    json_builder_set_member_name(b, "candidates");
    json_builder_begin_array(b);
    for (int c = 1; c < CAUSE_N; c++)
        if (rep->s[c].tried)
            json_score(b, rep, &rep->s[c], cause_name[c]);
    json_builder_end_array(b);
    json_pair(b, rep);
    json_builder_set_member_name(b, "failed");
    json_builder_begin_array(b);
    for (int c = 1; c < CAUSE_N; c++)
        if (rep->s[c].failed[0]) {
            json_builder_begin_object(b);
            bct_json_string(b, "cause", cause_name[c]);
            bct_json_string(b, "error", rep->s[c].failed);
            json_builder_set_member_name(b, "cost");
            json_builder_begin_object(b);
            bct_json_number(b, "wall_s", rep->s[c].seconds);
            bct_json_number(b, "cpu_s", rep->s[c].cpu_seconds);
            bct_json_int(b, "model_runs", rep->s[c].runs);
            json_builder_end_object(b);
            json_builder_end_object(b);
        }
    json_builder_end_array(b);
    bct_json_string(b, "selected", diag_answer_name(rep));
    json_builder_set_member_name(b, "selected_causes"); /* [] for none, one cause, or a pair's two */
    json_builder_begin_array(b);
    if (rep->selected != CAUSE_NONE)
        json_builder_add_string_value(b, cause_name[rep->selected]);
    if (rep->pair_named)
        json_builder_add_string_value(b, cause_name[rep->pair.r.cause]);
    json_builder_end_array(b);
    bct_json_number(b, "confidence", rep->confidence);
    bct_json_number(b, "ic_delta", rep->delta_ic);
    bct_json_string(b, "not_named_weakest", rep->weakest != CAUSE_NONE ? cause_name[rep->weakest] : "");
    bct_json_string(b, "not_named", rep->why_none ? cause_name[rep->refused] : "");
    bct_json_string(b, "not_named_because", rep->why_none ? rep->why_none : "");
    json_builder_set_member_name(b, "noise");
    json_builder_begin_object(b);
    bct_json_string(b, "source", rep->p.setup.volume_error > 0
                                     ? "volumes: given (--volume-error, a published error); others estimated"
                                     : "estimated from the baseline's residuals (prior shape x kappa)");
    bct_json_number(b, "volume_error_given", rep->p.setup.volume_error > 0 ? rep->p.setup.volume_error : NAN);
    bct_json_number(b, "kappa_volume", rep->p.use[OBS_VOLUME] ? rep->p.kappa[OBS_VOLUME] : NAN);
    bct_json_number(b, "kappa_diameters", rep->p.use[OBS_DX] ? rep->p.kappa[OBS_DX] : NAN);
    bct_json_number(b, "kappa_centroids", rep->p.use[OBS_CX] ? rep->p.kappa[OBS_CX] : NAN);
    bct_json_int(b, "dof_volume", rep->p.noise_dof[OBS_VOLUME]);
    bct_json_bool(b, "file_sd_ignored", rep->p.sd_ignored);
    json_builder_end_object(b);
    json_gain(b, rep);
    bct_json_string(b, "extended_config", extended);
    bct_json_string(b, "png", png);
    bct_json_number(b, "seconds", rep->seconds);
    json_builder_end_object(b);
    int rc = bct_json_write(b, path, err);
    g_object_unref(b);
    return rc;
}

static void print_profiles(const diag_report *rep, FILE *out)
{
    fprintf(out, "\n  what these data identify (profile of chi^2, 95%%: Delta chi^2 <= 3.84, dt refitted at each point):\n");
    for (int c = 1; c < CAUSE_N; c++) {
        const fit_profile *pr = &rep->s[c].prof;
        if (!rep->s[c].tried)
            continue;
        fprintf(out, "  %-13s %-32s %s = [%.3g, %.3g]%s%s, Delta chi^2 at the weakest effect %.3g\n",
                cause_name[c], identifiable(pr), fit_cause_key(rep->p.setup.family, c, 1), pr->lo, pr->hi,
                pr->bounded_lo ? "" : " (lower end: the search's)", pr->bounded_hi ? "" : " (upper end: the search's)",
                pr->delta_weakest);
    }
}

/* The best pair's row of the table (its weight: among the baseline, the
 * single causes and the pair) and its second cause's profile. */
static void print_pair(const diag_report *rep, FILE *out)
{
    const diag_score *s = &rep->pair;
    if (!s->tried)
        return;
    char par[160];
    int q = rep->main_obs;
    snprintf(par, sizeof par, "%s = %.3g, %s = %.3g +- %.2g", fit_cause_key(rep->p.setup.family, s->r.with_cause, 1),
             s->r.with_theta, fit_cause_key(rep->p.setup.family, s->r.cause, 1), s->r.theta, s->r.theta_se);
    fprintf(out, "  %-13s %-34s %10.4g %10.4g %8.3g %8.2f %7.3f %6ld %8.1f\n", rep->pair_name, par, s->heldout_rmse[q],
            s->heldout_max[q], s->heldout_z, s->aicc, s->weight, s->runs, s->seconds);
    fprintf(out, "  (two effects at once: %d pair(s) fitted, %s held at its estimate and the second cause searched "
                 "beside it; Delta chi^2 of %s at its weakest effect %.3g)\n",
            rep->pairs_tried, cause_name[s->r.with_cause], cause_name[s->r.cause], s->prof.delta_weakest);
}

void diag_print(const diag_report *rep, FILE *out)
{
    const bct_data *d = rep->d;
    int q = rep->main_obs, sel = rep->selected;
    const diag_score *ans = diag_answer(rep);
    fprintf(out, "data: %s (%zu visits), fitted on %s, held out: %s\n", d->file, d->n,
            isnan(rep->until) ? "all visits" : "visits up to the until day",
            !isnan(rep->until) ? "the visits after it"
            : rep->strict_loo  ? "leave-one-out, strict (every search rerun without the visit)"
                               : "leave-one-out");
    fprintf(out, "\nbaseline (dt = %.4g +- %.2g days per step) against %s [%s]:\n", rep->s[0].r.dt,
            rep->s[0].r.dt_se, obs_column[q], obs_unit[q]);
    fprintf(out, "  %6s %10s %10s %9s %7s %10s  %s\n", "day", "measured", "baseline", "residual", "z",
            sel ? diag_answer_name(rep) : "", "");
    for (size_t i = 0; i < d->n; i++) {
        double y = d->y[i][q], m = fit_predict(&rep->p, &rep->s[0].r, i, q);
        fprintf(out, "  %6g %10.4g %10.4g %+9.3g %+7.2f", d->day[i], y, m, y - m, (y - m) / fit_sigma_total(&rep->p, &rep->s[0].r, i, q));
        if (sel)
            fprintf(out, " %10.4g", fit_predict(&rep->p, &ans->r, i, q));
        fprintf(out, "  %s\n", i < rep->p.first ? "(initial cavity)" : rep->p.train[i] ? "fitted" : "held out");
    }
    double th = fit_half_volume_days(&rep->s[0].r);
    fprintf(out, "  half the initial volume at day %.3g +- %.2g (the model starts at %s, day %g)\n", rep->p.t0 + th,
            th * rep->s[0].r.dt_se / rep->s[0].r.dt, rep->p.setup.from_surgery ? "surgery" : "the first visit",
            rep->p.t0);
    const diag_pattern *p = &rep->pattern;
    fprintf(out, "  ");
    fit_print_noise(&rep->p, out);
    fprintf(out, "  pattern: %d sign runs in %d residuals, trend %+.3g z/day, diam_z - diam_x,y %+.2g mm, "
            "centroid drift (%+.2g, %+.2g, %+.2g) mm\n",
            p->sign_runs, p->n_resid, p->trend_per_day, p->anisotropy_mm, p->centroid_drift_mm[0],
            p->centroid_drift_mm[1], p->centroid_drift_mm[2]);
    fprintf(out, "\n  %-13s %-34s %10s %10s %8s %8s %7s %6s %8s\n", "cause", "parameter", "heldout", "max", "z", "AICc",
            "weight", "runs", "wall s");
    for (int c = 0; c < CAUSE_N; c++) {
        const diag_score *s = &rep->s[c];
        if (!s->tried)
            continue;
        char par[96];
        if (c == CAUSE_NONE && rep->p.setup.from_surgery)
            snprintf(par, sizeof par, "dt_days = %.3g, V0 = %.3g cm^3", s->r.dt, fit_initial_volume(&rep->p, &s->r));
        else if (c == CAUSE_NONE)
            snprintf(par, sizeof par, "dt_days = %.3g", s->r.dt);
        else
            snprintf(par, sizeof par, "%s = %.3g +- %.2g", fit_cause_key(rep->p.setup.family, c, 1),
                     s->r.theta, s->r.theta_se);
        fprintf(out, "  %-13s %-34s %10.4g %10.4g %8.3g %8.2f %7.3f %6ld %8.1f\n", cause_name[c], par,
                s->heldout_rmse[q], s->heldout_max[q], s->heldout_z, s->aicc, s->weight, s->runs, s->seconds);
    }
    print_pair(rep, out);
    for (int c = 1; c < CAUSE_N; c++)
        if (rep->s[c].tried && rep->s[c].r.infeasible)
            fprintf(out, "  %-13s searched where its model runs: %d ensembles failed and count as infeasible (%s)\n",
                    cause_name[c], rep->s[c].r.infeasible, rep->s[c].r.infeasible_msg);
    for (int c = 1; c < CAUSE_N; c++)
        if (rep->s[c].failed[0])
            fprintf(out, "  %-13s not diagnosed: its model run failed (%s); %ld model runs, %.1f s wall\n",
                    cause_name[c], rep->s[c].failed, rep->s[c].runs, rep->s[c].seconds);
    print_profiles(rep, out);
    if (isnan(rep->confidence))
        fprintf(out, "\nselected: none - the fitted visits cannot pay for a parameter (AICc needs n > k + 1): "
                     "the data cannot decide between the causes\n");
    else
        fprintf(out, "\nselected: %s (confidence %.2f, AICc %+.2f against the baseline)\n", diag_answer_name(rep),
                rep->confidence, rep->s[0].aicc - ans->aicc);
    if (rep->pair_why_not)
        fprintf(out, "not named: %s, the best pair (AICc %+.2f against the baseline, %+.2f against %s alone), but %s\n",
                rep->pair_name, rep->s[0].aicc - rep->pair.aicc, rep->s[rep->pair.r.with_cause].aicc - rep->pair.aicc,
                cause_name[rep->pair.r.with_cause], rep->pair_why_not);
    if (rep->why_none)
        fprintf(out, "not named: %s, best by AICc (%+.2f), but %s\n", cause_name[rep->refused], rep->delta_ic,
                rep->why_none);
    if (rep->weakest != CAUSE_NONE)
        fprintf(out, "not named: %s, best by AICc, but at %s = %.3g, the weakest effect tried: no sign of that "
                     "cause; a misfit of the baseline's curve shape (data from another model family do this)\n",
                cause_name[rep->weakest], fit_cause_key(rep->p.setup.family, rep->weakest, 1),
                rep->s[rep->weakest].r.theta);
    fprintf(out, "gain: held-out RMSE %.4g -> %.4g %s (seed spread %.2g / %.2g), max %.4g -> %.4g\n",
            rep->s[0].heldout_rmse[q], ans->heldout_rmse[q], obs_unit[q], rep->s[0].heldout_rmse_sd,
            ans->heldout_rmse_sd, rep->s[0].heldout_max[q], ans->heldout_max[q]);
    long runs = rep->pair.runs;
    for (int c = 0; c < CAUSE_N; c++)
        runs += rep->s[c].runs;
    fprintf(out, "(%.1f s, %ld model runs", rep->seconds, runs);
    if (rep->model.coupled)
        fprintf(out, "; coupled model: %s on a %.3g mm mesh, solved every %ld steps, tgf %s", rep->model.mechanics,
                rep->model.voxel_mm, rep->model.every, rep->model.tgf[0] ? rep->model.tgf : "none");
    fprintf(out, ")\n");
}

/* ---- figure: the main column against days (data, baseline, extended) and
 * the standardised residuals below ---- */

typedef struct frame {
    double x0, y0, w, h, xmax, ymin, ymax;
} frame;

static double fx(const frame *f, double x) { return f->x0 + f->w * x / f->xmax; }
static double fy(const frame *f, double y) { return f->y0 + f->h * (1 - (y - f->ymin) / (f->ymax - f->ymin)); }

static void curve(cairo_t *cr, const frame *f, const diag_report *rep, const fit_result *r)
{
    int q = rep->main_obs;
    for (int k = 0; k <= 200; k++) {
        double t0 = rep->p.t0, day = t0 + (f->xmax - t0) * k / 200;
        double m = fit_curve_at(&r->curve, q, (day - t0) / r->dt, -1);
        if (q == OBS_VOLUME && rep->p.setup.from_surgery)
            m *= r->bias; /* the fitted initial volume */
        k ? cairo_line_to(cr, fx(f, day), fy(f, m)) : cairo_move_to(cr, fx(f, day), fy(f, m));
    }
    cairo_stroke(cr);
}

static void axes(cairo_t *cr, const frame *f, const char *label)
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, f->x0, f->y0, f->w, f->h);
    cairo_stroke(cr);
    cairo_move_to(cr, f->x0, f->y0 - 6);
    cairo_show_text(cr, label);
    char t[32];
    for (int k = 0; k <= 4; k++) {
        snprintf(t, sizeof t, "%.3g", f->xmax * k / 4);
        cairo_move_to(cr, fx(f, f->xmax * k / 4) - 8, f->y0 + f->h + 14);
        cairo_show_text(cr, t);
        snprintf(t, sizeof t, "%.3g", f->ymin + (f->ymax - f->ymin) * k / 4);
        cairo_move_to(cr, f->x0 - 40, fy(f, f->ymin + (f->ymax - f->ymin) * k / 4) + 4);
        cairo_show_text(cr, t);
    }
}

int diag_write_png(const diag_report *rep, const char *path, bct_error *err)
{
    const bct_data *d = rep->d;
    int q = rep->main_obs, sel = rep->selected;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 760, 620);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_font_size(cr, 12);
    cairo_set_line_width(cr, 1.5);
    frame top = {70, 40, 660, 330, d->day[d->n - 1] * 1.05 + 1, 0, 0};
    for (size_t i = 0; i < d->n; i++)
        top.ymax = fmax(top.ymax, d->y[i][q] * 1.15);
    for (int m = 0; q == OBS_VOLUME && rep->p.setup.from_surgery && m < 2; m++) /* the fitted V0s */
        top.ymax = fmax(top.ymax, 1.05 * fit_initial_volume(&rep->p, m ? &diag_answer(rep)->r : &rep->s[0].r));
    top.ymax = top.ymax > 0 ? top.ymax : 1;
    char label[160];
    snprintf(label, sizeof label, "%s [%s] vs day: data (dots), baseline (blue), %s (red)", obs_column[q],
             obs_unit[q], sel ? diag_answer_name(rep) : "no extension");
    axes(cr, &top, label);
    cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
    curve(cr, &top, rep, &rep->s[0].r);
    if (sel) {
        cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
        curve(cr, &top, rep, &diag_answer(rep)->r);
    }
    frame bot = {70, 430, 660, 150, top.xmax, -4, 4};
    axes(cr, &bot, "standardised residuals (measured - model)/sd; open = held out");
    cairo_move_to(cr, bot.x0, fy(&bot, 0));
    cairo_line_to(cr, bot.x0 + bot.w, fy(&bot, 0));
    cairo_stroke(cr);
    for (size_t i = 0; i < d->n; i++) {
        if (isnan(d->y[i][q]))
            continue;
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_arc(cr, fx(&top, d->day[i]), fy(&top, d->y[i][q]), 4, 0, 2 * M_PI);
        cairo_fill(cr);
        for (int m = 0; m < (sel ? 2 : 1); m++) {
            const fit_result *r = m ? &diag_answer(rep)->r : &rep->s[0].r;
            double z = (d->y[i][q] - fit_predict(&rep->p, r, i, q)) / fit_sigma_total(&rep->p, r, i, q);
            z = fmax(-4, fmin(4, z));
            m ? cairo_set_source_rgb(cr, 0.85, 0.1, 0.1) : cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
            cairo_arc(cr, fx(&bot, d->day[i]) + 4 * m, fy(&bot, z), 4, 0, 2 * M_PI);
            rep->p.train[i] || i < rep->p.first ? cairo_fill(cr) : cairo_stroke(cr);
        }
    }
    cairo_destroy(cr);
    int rc = cairo_surface_write_to_png(s, path) != CAIRO_STATUS_SUCCESS;
    cairo_surface_destroy(s);
    return rc ? bct_error_set(err, "%s: cannot write the PNG", path) : 0;
}

int diag_write_config(const diag_report *rep, int cause, const char *path, bct_error *err)
{
    int nl, nr;
    fit_setup s = rep->p.setup;
    /* the selected cause of a named pair: the pair's result, both keys */
    const fit_result *r = cause == rep->selected ? &diag_answer(rep)->r : &rep->s[cause].r;
    const char *name = cause == rep->selected ? diag_answer_name(rep) : cause_name[cause];
    if (s.from_surgery)
        fit_setup_scale_volume(&s, r->bias); /* the cavity at surgery */
    char **lat = fit_model_overrides(&s, NULL, 0, &nl, err);
    char **res = fit_result_overrides(&rep->p, r, &nr);
    const char **all = lat && res ? malloc((size_t)(nl + nr + 1) * sizeof *all) : NULL;
    int rc = -1;
    if (all) {
        for (int i = 0; i < nl; i++)
            all[i] = lat[i];
        for (int i = 0; i < nr; i++)
            all[nl + i] = res[i];
        char maxd[64];
        snprintf(maxd, sizeof maxd, "run.max_days=%.6g", rep->d->day[rep->d->n - 1] - rep->p.t0 + 30);
        all[nl + nr] = maxd;
        bct_config *c = bct_config_load(rep->p.setup.config, NULL, all, nl + nr + 1, err);
        char *text = c ? bct_config_to_text(c) : NULL;
        FILE *f = text ? fopen(path, "w") : NULL;
        /* Escaped: a newline in a file name would end the comment line. */
        char *epath = g_strescape(path, NULL), *econf = g_strescape(rep->p.setup.config, NULL),
             *edata = g_strescape(rep->d->file, NULL);
        if (f) {
            fprintf(f, "# %s - written by bct diagnose from %s and %s: %s%s on the fitting lattice,\n"
                       "# %s, dt_days fitted%s.\n",
                    epath, econf, edata, cause ? "the model extended by " : "the baseline",
                    cause ? name : "",
                    rep->p.setup.from_surgery ? "the fitted initial cavity at surgery" : "the measured initial cavity",
                    cause == CAUSE_US_BIAS ? " (us_bias is a measurement model: no key here)" : "");
            fputs(text, f);
            rc = fclose(f) ? -1 : 0;
        }
        if (c && rc)
            bct_error_set(err, "%s: cannot write", path);
        g_free(text), g_free(epath), g_free(econf), g_free(edata);
        bct_config_destroy(c);
    }
    fit_strv_free(lat, nl), fit_strv_free(res, nr);
    free(all);
    return rc;
}
