/* shrink.c - an example healing plugin built against the installed bct SDK:
 * the wound is a sphere whose radius closes at a constant speed,
 * R(t) = R0 - v t (v = closure_mm_per_day), and the cavity is every lattice
 * site inside it. A model of nothing in particular; it shows the whole ABI:
 * a typed, ranged parameter, the domain, the HCP lattice, the cavity. */
#include <bct_plugin.h>
#include <math.h>
#include <stdlib.h>

typedef struct shrink {
    bct_domain d;
    double v;                    /* closure speed, mm/day (an assumption) */
    int32_t *i, *j, *k;          /* the cavity sites of the last step */
} shrink;

static int create(const bct_domain *d, bct_params *p, void **self, bct_error *err)
{
    double v;
    if (bct_params_double(p, "closure_mm_per_day", 0.5, 0, 100, &v, err))
        return -1;
    size_t n = (size_t)d->nx * d->ny * d->nz;
    shrink *s = calloc(1, sizeof *s);
    if (!s || !(s->i = malloc(n * sizeof *s->i)) || !(s->j = malloc(n * sizeof *s->j)) ||
        !(s->k = malloc(n * sizeof *s->k))) {
        if (s)
            free(s->i), free(s->j), free(s->k);
        free(s);
        return bct_error_set(err, "shrink: out of memory for %zu sites", n);
    }
    s->d = *d, s->v = v;
    *self = s;
    return 0;
}

/* Site (i, j, k) of the HCP lattice, lattice frame, mm (DESIGN 7.1). */
static void site(const bct_domain *d, int i, int j, int k, double x[3])
{
    double r = d->site_radius_mm;
    x[0] = d->origin_mm[0] + r * (2.0 * i + ((j + k) % 2));
    x[1] = d->origin_mm[1] + r * sqrt(3.0) * (j + (k % 2) / 3.0);
    x[2] = d->origin_mm[2] + r * 2.0 * sqrt(6.0) / 3.0 * k;
}

static int step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    shrink *s = self;
    const bct_domain *d = &s->d;
    double R = fmax(0.0, d->wound_radius_mm - s->v * in->t_days), lo[3], hi[3], sum[3] = {0, 0, 0};
    int32_t n = 0;
    for (int a = 0; a < 3; a++)
        lo[a] = INFINITY, hi[a] = -INFINITY;
    for (int k = 0; k < d->nz; k++)
        for (int j = 0; j < d->ny; j++)
            for (int i = 0; i < d->nx; i++) {
                double x[3], r2 = 0;
                site(d, i, j, k, x);
                for (int a = 0; a < 3; a++)
                    r2 += (x[a] - d->wound_center_mm[a]) * (x[a] - d->wound_center_mm[a]);
                if (r2 >= R * R)
                    continue;
                s->i[n] = i, s->j[n] = j, s->k[n] = k, n++;
                for (int a = 0; a < 3; a++)
                    sum[a] += x[a], lo[a] = fmin(lo[a], x[a]), hi[a] = fmax(hi[a], x[a]);
            }
    bct_cavity *c = &out->cavity;
    double r = d->site_radius_mm;
    c->dims[0] = d->nx, c->dims[1] = d->ny, c->dims[2] = d->nz;
    c->site_radius_mm = r;
    for (int a = 0; a < 3; a++) {
        c->origin_mm[a] = d->origin_mm[a];
        c->centroid_mm[a] = n ? sum[a] / n : 0;
        c->diameters_mm[a] = n ? hi[a] - lo[a] + 2 * r : 0;
    }
    c->volume_mm3 = n * 4 * sqrt(2.0) * r * r * r;   /* one Voronoi cell per site */
    c->cells = (int64_t)d->nx * d->ny * d->nz - n;
    c->closed = n == 0;
    c->n = n, c->i = s->i, c->j = s->j, c->k = s->k;
    out->metric = R;
    return 0;
}

static void destroy(void *self)
{
    shrink *s = self;
    free(s->i), free(s->j), free(s->k);
    free(s);
}

static const bct_plugin ops = {.abi = BCT_PLUGIN_ABI, .name = "shrink", .role = "healing",
                               .version = "1.0", .create = create, .step = step, .destroy = destroy};

const bct_plugin *bct_plugin_entry(void)
{
    return &ops;
}
