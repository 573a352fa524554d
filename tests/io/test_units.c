/* test_units.c - the record's units and dimension scales. A record made the
 * way the logger makes one (bct_run_record_create with the first step's
 * strain grid, whose unit_raw is the mechanics' "J/m^3"), then 4 synthetic
 * steps: every dataset carries a CF `units` attribute in UDUNITS spelling
 * (the old free-text `unit` too, for old readers), the strain energy before
 * normalisation is "J m-3" (/series/strain_max, /fields/strain_energy_max:
 * the raw unit used to be dropped), and the HDF5 dimension scales are
 * attached: /series/step and t_days on the series' rows, <f>_step on the
 * fields' rows, /lattice/k, j, i on their z, y, x axes, /cavity/steps and
 * /outcome/step on their entries. Usage: test_units WORKDIR */
#include "check.h"
#include "run_record.h"
#include "synth.h"

#include <hdf5.h>
#include <hdf5_hl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int check_failures = 0;

static char *string_attr(hid_t obj, const char *name)
{
    if (H5Aexists(obj, name) <= 0)
        return NULL;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT), t = H5Aget_type(a);
    size_t n = H5Tget_size(t);
    char *s = calloc(n + 1, 1);
    if (H5Aread(a, t, s) < 0)
        s[0] = 0;
    H5Tclose(t);
    H5Aclose(a);
    return s;
}

typedef struct visit {
    int datasets, with_units;
    char missing[512];
} visit;

static herr_t on_object(hid_t f, const char *name, const H5O_info_t *info, void *data)
{
    visit *v = data;
    if (info->type != H5O_TYPE_DATASET)
        return 0;
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    char *u = string_attr(d, "units");
    v->datasets++;
    v->with_units += u && *u;
    if (!(u && *u) && strlen(v->missing) + strlen(name) + 3 < sizeof v->missing)
        strcat(strcat(v->missing, " /"), name);
    free(u);
    H5Dclose(d);
    return 0;
}

static void expect_units(hid_t f, const char *dset, const char *units, const char *unit)
{
    hid_t d = H5Dopen2(f, dset, H5P_DEFAULT);
    char *u = d < 0 ? NULL : string_attr(d, "units"), *old = d < 0 ? NULL : string_attr(d, "unit");
    CHECK(u && !strcmp(u, units), "%s: units `%s`, want `%s`", dset, u ? u : "(none)", units);
    CHECK(!unit || (old && !strcmp(old, unit)), "%s: the old unit `%s`, want `%s`", dset, old ? old : "(none)",
          unit ? unit : "");
    free(u), free(old);
    if (d >= 0)
        H5Dclose(d);
}

static herr_t scale_name(hid_t did, unsigned dim, hid_t scale, void *data)
{
    H5Iget_name(scale, data, 64);
    return 1;
}

/* The (first) scale on dimension dim of dset is the dataset `scale`. */
static void expect_scale(hid_t f, const char *dset, unsigned dim, const char *scale)
{
    hid_t d = H5Dopen2(f, dset, H5P_DEFAULT);
    char name[64] = "";
    int n = d < 0 ? -1 : H5DSget_num_scales(d, dim);
    if (n > 0)
        H5DSiterate_scales(d, dim, NULL, scale_name, name);
    CHECK(n > 0 && !strcmp(name, scale), "%s dimension %u: scale `%s` (%d scales), want %s", dset, dim, name, n,
          scale);
    if (d >= 0)
        H5Dclose(d);
}

static bct_record *create(const char *path)
{
    static const char *ini = "[run]\nname = units\n[domain]\nnx = 20\nny = 22\nnz = 18\nsite_radius_mm = 0.5\n"
                             "wound_radius_mm = 3.2\ndt_days = 0.5\n[mechanics]\nplugin = prescribed\n"
                             "[healing]\nplugin = ca-hcp\n";
    bct_error err = { 0 };
    bct_config *c = bct_config_load(NULL, ini, NULL, 0, &err);
    CHECK(c, "config: %s", err.msg);
    if (!c)
        return NULL;
    bct_grid strain = { .layout = BCT_GRID_LATTICE, .quantity = "strain_energy_normalised", .unit = "1",
                        .unit_raw = "J/m^3" };
    const bct_grid *first[BCT_FIELDS] = { &strain, NULL };
    bct_record *r = bct_run_record_create(c, "units-1", NULL, path, 1, first, &err);
    CHECK(r, "bct_run_record_create: %s", err.msg);
    for (int s = 0; r && s < 4; s++)
        CHECK(syn_step(r, s, 4, &err) == 0, "step %d: %s", s, err.msg);
    bct_config_destroy(c);
    return r;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_units WORKDIR\n");
        return 2;
    }
    mkdir(argv[1], 0755);
    char path[1024];
    snprintf(path, sizeof path, "%s/units.h5", argv[1]);
    bct_record *r = create(path);
    bct_error err = { 0 };
    CHECK(!r || bct_record_close(r, &err) == 0, "close: %s", err.msg);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    CHECK(f >= 0, "%s does not open", path);
    if (f < 0)
        return 1;
    visit v = { 0 };
    H5Ovisit(f, H5_INDEX_NAME, H5_ITER_INC, on_object, &v);
    CHECK(v.datasets > 40 && v.with_units == v.datasets, "%d of %d datasets have a `units` attribute; not:%s",
          v.with_units, v.datasets, v.missing);
    expect_units(f, "/series/t_days", "day", "d");
    expect_units(f, "/series/volume_mm3", "mm3", "mm^3");
    expect_units(f, "/series/step", "1", NULL);
    expect_units(f, "/series/wall_s_tgf", "s", NULL);
    expect_units(f, "/series/strain_max", "J m-3", NULL);
    expect_units(f, "/fields/strain_energy_max", "J m-3", NULL);
    expect_units(f, "/fields/tgf_max", "1", NULL);
    expect_units(f, "/fields/strain_energy", "1", NULL);
    expect_units(f, "/lattice/xyz", "mm", NULL);
    expect_units(f, "/outcome/dent_area_cm2", "cm2", "cm^2");
    expect_units(f, "/outcome/seroma_pressure_Pa", "Pa", "Pa");
    expect_scale(f, "/series/volume_mm3", 0, "/series/step");
    expect_scale(f, "/series/centroid_mm", 0, "/series/step");
    expect_scale(f, "/fields/strain_energy", 0, "/fields/strain_energy_step");
    expect_scale(f, "/fields/tgf_max", 0, "/fields/tgf_step");
    expect_scale(f, "/fields/tgf", 1, "/lattice/k");
    expect_scale(f, "/fields/tgf", 2, "/lattice/j");
    expect_scale(f, "/fields/strain_energy", 3, "/lattice/i");
    expect_scale(f, "/cavity/counts", 0, "/cavity/steps");
    expect_scale(f, "/outcome/bra_mm", 0, "/outcome/step");
    hid_t t = H5Dopen2(f, "/series/volume_mm3", H5P_DEFAULT);
    CHECK(H5DSget_num_scales(t, 0) == 2, "/series/volume_mm3 rows: step and t_days, %d scales",
          H5DSget_num_scales(t, 0));
    H5Dclose(t);
    H5Fclose(f);
    if (check_failures)
        fprintf(stderr, "test_units: %d failures\n", check_failures);
    else
        printf("test_units: ok\n");
    return check_failures ? 1 : 0;
}
