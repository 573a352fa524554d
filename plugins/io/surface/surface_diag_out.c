/* surface_diag_out.c - what `bct surface diagnose` writes: the table, the
 * JSON (the shape of bct diagnose's), the extended config, and the tool's
 * command line. */
#include <glib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_opts.h"
#include "config.h"
#include "json_out.h"
#include "surface_diagnose.h"

void surface_diagnose_print(const surf_report *rep, FILE *out)
{
    const surf_cand *b = &rep->c[SURF_CAUSE_NONE];
    fprintf(out, "scan %s: %zu points, %d held-out sectors about the anterior axis (", rep->o.scan, rep->n,
            SURF_FOLDS);
    for (int f = 0; f < SURF_FOLDS; f++)
        fprintf(out, "%s%d", f ? " " : "", rep->sector_n[f]);
    fprintf(out, " points); the model: %s, posture %s\n", rep->o.config, rep->posture);
    fprintf(out, "%-10s %-9s %9s %12s %8s %11s %7s %5s %8s %7s\n", "cause", "value", "RMS (mm)", "held (mm)",
            "gain t", "dAICc", "weight", "runs", "FE (s)", "");
    for (int k = 0; k < SURF_CAUSE_N; k++) {
        const surf_cand *c = &rep->c[k];
        if (!c->tried)
            continue;
        fprintf(out, "%-10s %-9s %9.3f %12.3f %8.2f %11.1f %7.3f %5d %8.1f %s\n", surface_cause_name[k], c->value,
                c->rms_mm, c->held_rms_mm, c->gain_t, c->aicc - b->aicc, c->weight, c->runs, c->seconds,
                k == rep->selected ? "<- named" : rep->apart[k] ? "(not told apart)" : "");
    }
    const surf_cand *s = &rep->c[rep->selected];
    fprintf(out, "named: %s", surface_cause_name[rep->selected]);
    if (rep->selected == SURF_CAUSE_STIFFNESS)
        fprintf(out, " (mu_fat_kPa and mu_gland_kPa x %s, +- %.2g%% white-noise standard error)", s->value,
                100 * s->se_theta);
    else if (rep->selected == SURF_CAUSE_SKIN)
        fprintf(out, " (mu_skin_kPa x %s, +- %.2g%% white-noise standard error)", s->value, 100 * s->se_theta);
    else if (rep->selected)
        fprintf(out, " (%s = %s)", rep->selected == SURF_CAUSE_POSTURE ? "gravity_dir" : "imaged_posture",
                s->value);
    fprintf(out, "; RMS %.3f -> %.3f mm, held out %.3f -> %.3f mm\n", b->rms_mm, s->rms_mm, b->held_rms_mm,
            s->held_rms_mm);
    for (int k = 1; k < SURF_CAUSE_N; k++)
        if (rep->apart[k] && rep->c[k].passes)
            fprintf(out, "%s and %s are not told apart by the held-out sectors (both pass)\n",
                    surface_cause_name[rep->selected], surface_cause_name[k]);
        else if (rep->apart[k])
            fprintf(out, "%s and %s are not told apart: %s fits better in AICc (%+.1f against %+.1f) but its "
                    "held-out gain over the baseline is uneven across the sectors (t %.2f < 2)\n",
                    surface_cause_name[rep->selected], surface_cause_name[k], surface_cause_name[k],
                    rep->c[k].aicc - b->aicc, s->aicc - b->aicc, rep->c[k].gain_t);
    fprintf(out, "noise estimate (RMS distance of the named model): %.3f mm; %.1f s in all\n", rep->noise_mm,
            rep->seconds);
}

static void json_cand(JsonBuilder *jb, const surf_report *rep, int k)
{
    const surf_cand *c = &rep->c[k];
    json_builder_begin_object(jb);
    bct_json_string(jb, "cause", surface_cause_name[k]);
    bct_json_string(jb, "value", c->value);
    bct_json_number(jb, "stiffness_scale", k == SURF_CAUSE_STIFFNESS ? exp(c->theta) : NAN);
    bct_json_number(jb, "skin_scale", k == SURF_CAUSE_SKIN ? exp(c->theta) : NAN);
    bct_json_number(jb, "se_ln_scale", c->se_theta);
    bct_json_int(jb, "parameters", c->k);
    bct_json_number(jb, "rms_mm", c->rms_mm);
    bct_json_number(jb, "heldout_rms_mm", c->held_rms_mm);
    bct_json_number(jb, "heldout_gain_t", k ? c->gain_t : NAN);
    bct_json_number(jb, "aicc", c->aicc);
    bct_json_number(jb, "akaike_weight", c->weight);
    bct_json_bool(jb, "passes", c->passes);
    bct_json_bool(jb, "not_told_apart", rep->apart[k]);
    bct_json_int(jb, "fe_runs", c->runs);
    bct_json_number(jb, "fe_seconds", c->seconds);
    json_builder_set_member_name(jb, "overrides");
    json_builder_begin_array(jb);
    for (int i = 0; i < c->nover; i++)
        json_builder_add_string_value(jb, c->over[i]);
    json_builder_end_array(jb);
    json_builder_end_object(jb);
}

int surface_diagnose_json(const surf_report *rep, const char *path, const char *extended, bct_error *err)
{
    JsonBuilder *jb = json_builder_new();
    json_builder_begin_object(jb);
    bct_json_string(jb, "tool", "bct surface diagnose");
    bct_json_string(jb, "scan", rep->o.scan);
    bct_json_string(jb, "config", rep->o.config);
    bct_json_string(jb, "posture", rep->posture);
    bct_json_int(jb, "points", (long long)rep->n);
    bct_json_int(jb, "folds", SURF_FOLDS);
    bct_json_number(jb, "min_delta", rep->o.min_delta);
    bct_json_string(jb, "selected", surface_cause_name[rep->selected]);
    bct_json_number(jb, "rms_before_mm", rep->c[SURF_CAUSE_NONE].rms_mm);
    bct_json_number(jb, "rms_after_mm", rep->c[rep->selected].rms_mm);
    bct_json_number(jb, "heldout_before_mm", rep->c[SURF_CAUSE_NONE].held_rms_mm);
    bct_json_number(jb, "heldout_after_mm", rep->c[rep->selected].held_rms_mm);
    bct_json_number(jb, "noise_estimate_mm", rep->noise_mm);
    bct_json_number(jb, "seconds", rep->seconds);
    bct_json_string(jb, "extended_config", extended);
    json_builder_set_member_name(jb, "candidates");
    json_builder_begin_array(jb);
    for (int k = 0; k < SURF_CAUSE_N; k++)
        if (rep->c[k].tried)
            json_cand(jb, rep, k);
    json_builder_end_array(jb);
    json_builder_end_object(jb);
    int rc = bct_json_write(jb, path, err);
    g_object_unref(jb);
    return rc;
}

int surface_diagnose_config(const surf_report *rep, int cause, const char *path, bct_error *err)
{
    const surf_cand *c = &rep->c[cause];
    const char *over[4];
    for (int i = 0; i < c->nover; i++)
        over[i] = c->over[i];
    bct_config *cf = bct_config_load(rep->o.config, NULL, over, c->nover, err);
    char *text = cf ? bct_config_to_text(cf) : NULL;
    FILE *f = text ? fopen(path, "w") : NULL;
    int rc = -1;
    char *epath = g_strescape(path, NULL), *econf = g_strescape(rep->o.config, NULL),
         *escan = g_strescape(rep->o.scan, NULL);
    if (f) {
        fprintf(f, "# %s - written by bct surface diagnose from %s and the scan %s:\n# %s%s%s (RMS %.3f -> %.3f mm).\n",
                epath, econf, escan, cause ? "the mechanics extended by " : "the baseline (no extension earned its "
                "parameter)", cause ? surface_cause_name[cause] : "", cause ? "" : "",
                rep->c[SURF_CAUSE_NONE].rms_mm, c->rms_mm);
        fputs(text, f);
        rc = fclose(f) ? -1 : 0;
    }
    if (cf && rc)
        bct_error_set(err, "%s: cannot write", path);
    g_free(text), g_free(epath), g_free(econf), g_free(escan);
    bct_config_destroy(cf);
    return rc;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: bct surface diagnose SCAN [--config FILE] [--candidates LIST] [--voxel-mm V]\n"
               "                            [--min-delta D] [--json FILE] [--out-config FILE] [--force]\n"
               "\n"
               "Why the model's pre-operative skin misses the surface scan SCAN (PLY or XYZ, mm),\n"
               "and which extension of the mechanics mends it. Runs FILE's mechanics plugin in\n"
               "this process (no cavity: the intact breast under gravity), registers the scan\n"
               "(principal axes, point-to-plane ICP) and fits each candidate with the FE solve\n"
               "in the loop:\n"
               "  stiffness  one scale on mu_fat_kPa and mu_gland_kPa (GSL Brent on its log)\n"
               "  skin       a scale on mu_skin_kPa (the same)\n"
               "  posture    gravity_dir (standing, supine, prone)\n"
               "  unloaded   the geometry was imaged under load: imaged_posture (the mechanics\n"
               "             computes the unloaded shape by inverse iteration, then loads it\n"
               "             in the config's posture)\n"
               "The scan is cut into %d sectors about the anterior axis; each is held out in\n"
               "turn, the candidate refitted on the others. A candidate is named when its\n"
               "held-out error beats the baseline's (paired t > 2 over the sectors) and its\n"
               "AICc beats the baseline's by D; the lowest AICc of those; otherwise none.\n"
               "Prints progress, every FE run, the cost per candidate and the table.\n"
               "\n"
               "  --config FILE     mechanics config (examples/default.ini)\n"
               "  --candidates L    comma-separated subset of stiffness,skin,posture,unloaded (all)\n"
               "  --voxel-mm V      voxel_mm for every FE run (the config's; coarser is faster)\n"
               "  --min-delta D     AICc margin a candidate must earn (4)\n"
               "  --json FILE       the report as JSON\n"
               "  --out-config FILE the extended config (surface_extended.ini)\n"
               "  --force           overwrite existing files\n"
               "\nexample:\n  bct surface synth scan.ply --cause posture --posture supine\n"
               "  bct surface diagnose scan.ply --voxel-mm 8 --json diag.json\n", SURF_FOLDS);
}

static int parse_candidates(const char *s, unsigned *mask)
{
    *mask = 0;
    char **v = g_strsplit(s, ",", -1);
    int rc = 0;
    for (char **p = v; *p; p++) {
        int c = surface_cause_index(g_strstrip(*p));
        if (c <= 0)
            rc = -1;
        else
            *mask |= 1u << c;
    }
    g_strfreev(v);
    return rc;
}

int surface_diagnose_main(int argc, char **argv)
{
    surf_opts o;
    surface_diagnose_defaults(&o);
    const char *config = NULL, *cands = NULL, *voxel = NULL, *json = NULL, *outc = NULL;
    int force = 0;
    GOptionEntry entries[] = {
        {"config", 0, 0, G_OPTION_ARG_FILENAME, &config, "mechanics config", "FILE"},
        {"candidates", 0, 0, G_OPTION_ARG_STRING, &cands, "candidates", "L"},
        {"voxel-mm", 0, 0, G_OPTION_ARG_STRING, &voxel, "voxel_mm for every FE run", "V"},
        {"min-delta", 0, 0, G_OPTION_ARG_DOUBLE, &o.min_delta, "AICc margin", "D"},
        {"json", 0, 0, G_OPTION_ARG_FILENAME, &json, "JSON report", "FILE"},
        {"out-config", 0, 0, G_OPTION_ARG_FILENAME, &outc, "extended config", "FILE"},
        {"force", 0, 0, G_OPTION_ARG_NONE, &force, "overwrite", NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL}};
    bct_cli cli = {.name = "bct surface diagnose", .usage = usage, .entries = entries, .min_operands = 1,
                   .max_operands = 1, .operands = "SCAN"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (cands && parse_candidates(cands, &o.candidates))
        return bct_cli_error(&cli, "--candidates %s: expected a list of stiffness, skin, posture, unloaded", cands);
    char *end;
    if (voxel && !(strtod(voxel, &end) >= 0.5 && !*end))
        return bct_cli_error(&cli, "--voxel-mm %s: expected a number >= 0.5", voxel);
    if (!(o.min_delta >= 0))
        return bct_cli_error(&cli, "--min-delta %g: expected >= 0", o.min_delta);
    outc = outc ? outc : "surface_extended.ini";
    const char *outs[2] = {outc, json};
    for (int i = 0; i < 2; i++)
        if (outs[i] && !force && g_file_test(outs[i], G_FILE_TEST_EXISTS))
            return bct_cli_error(&cli, "%s exists (--force to overwrite)", outs[i]);
    o.config = config ? config : o.config;
    o.scan = ops[0];
    o.voxel_mm = voxel;
    if (!g_file_test(o.config, G_FILE_TEST_IS_REGULAR))
        return bct_cli_error(&cli, "%s: no such config file", o.config);
    bct_error err = {0};
    surf_report rep;
    if (surface_diagnose_run(&o, &rep, &err)) {
        fprintf(stderr, "bct surface diagnose: %s\n", err.msg);
        return strstr(err.msg, o.scan) || strstr(err.msg, o.config) ? 2 : 1;
    }
    surface_diagnose_print(&rep, stdout);
    rc = surface_diagnose_config(&rep, rep.selected, outc, &err) ||
         (json && surface_diagnose_json(&rep, json, outc, &err)) ? 1 : 0;
    if (rc)
        fprintf(stderr, "bct surface diagnose: %s\n", err.msg);
    else
        printf("extended config: %s%s%s\n", outc, json ? "; JSON: " : "", json ? json : "");
    return rc;
}
