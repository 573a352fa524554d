/* fe_output.c - VTU and PLY writers (ASCII: small, diffable, read anywhere). */
#include "fe_output.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

static void write_points(FILE *f, const fe_model *M)
{
    const fe_mesh *m = M->mesh;
    fprintf(f, "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for (size_t a = 0; a < m->nn; a++)
        fprintf(f, "%.6f %.6f %.6f\n", 1e3 * (m->X[3 * a] + M->u[3 * a]), 1e3 * (m->X[3 * a + 1] + M->u[3 * a + 1]),
                1e3 * (m->X[3 * a + 2] + M->u[3 * a + 2]));
    fprintf(f, "</DataArray></Points>\n");
}

static void write_cells(FILE *f, const fe_model *M, size_t nact)
{
    const fe_mesh *m = M->mesh;
    fprintf(f, "<Cells><DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n");
    for (size_t e = 0; e < m->ne; e++)
        if (M->active[e])
            fprintf(f, "%d %d %d %d\n", m->tet[4 * e], m->tet[4 * e + 1], m->tet[4 * e + 2], m->tet[4 * e + 3]);
    fprintf(f, "</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for (size_t c = 1; c <= nact; c++)
        fprintf(f, "%zu\n", 4 * c);
    fprintf(f, "</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for (size_t c = 0; c < nact; c++)
        fprintf(f, "10\n"); /* VTK_TETRA */
    fprintf(f, "</DataArray></Cells>\n");
}

static void write_data(FILE *f, const fe_model *M, const double *Eelem)
{
    const fe_mesh *m = M->mesh;
    fprintf(f, "<PointData Vectors=\"displacement_mm\"><DataArray type=\"Float64\" Name=\"displacement_mm\" "
               "NumberOfComponents=\"3\" format=\"ascii\">\n");
    for (size_t a = 0; a < m->nn; a++)
        fprintf(f, "%.6f %.6f %.6f\n", 1e3 * M->u[3 * a], 1e3 * M->u[3 * a + 1], 1e3 * M->u[3 * a + 2]);
    fprintf(f, "</DataArray></PointData>\n<CellData><DataArray type=\"UInt8\" Name=\"label\" format=\"ascii\">\n");
    for (size_t e = 0; e < m->ne; e++)
        if (M->active[e])
            fprintf(f, "%u\n", m->label[e]);
    fprintf(f, "</DataArray>\n");
    if (Eelem) {
        fprintf(f, "<DataArray type=\"Float64\" Name=\"strain_energy_J_m3\" format=\"ascii\">\n");
        for (size_t e = 0; e < m->ne; e++)
            if (M->active[e])
                fprintf(f, "%.6g\n", Eelem[e]);
        fprintf(f, "</DataArray>\n");
    }
    fprintf(f, "</CellData>\n");
}

int fe_write_vtu(const fe_model *M, const double *Eelem, const char *path, bct_error *err)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return bct_error_set(err, "%s: cannot write the deformed mesh: %s", path, strerror(errno));
    size_t nact = 0;
    for (size_t e = 0; e < M->mesh->ne; e++)
        nact += M->active[e];
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
               "<UnstructuredGrid><Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n",
            M->mesh->nn, nact);
    write_points(f, M);
    write_cells(f, M, nact);
    write_data(f, M, Eelem);
    fprintf(f, "</Piece></UnstructuredGrid></VTKFile>\n");
    if (fclose(f))
        return bct_error_set(err, "%s: write failed: %s", path, strerror(errno));
    return 0;
}

int fe_write_ply(const fe_model *M, const char *path, bct_error *err)
{
    const fe_mesh *m = M->mesh;
    FILE *f = fopen(path, "w");
    if (!f)
        return bct_error_set(err, "%s: cannot write the skin point cloud: %s", path, strerror(errno));
    size_t n = 0;
    for (size_t a = 0; a < m->nn; a++)
        n += m->surface[a];
    fprintf(f, "ply\nformat ascii 1.0\ncomment bct skin surface, deformed, mm\nelement vertex %zu\n"
               "property float x\nproperty float y\nproperty float z\nend_header\n",
            n);
    for (size_t a = 0; a < m->nn; a++)
        if (m->surface[a])
            fprintf(f, "%.4f %.4f %.4f\n", 1e3 * (m->X[3 * a] + M->u[3 * a]), 1e3 * (m->X[3 * a + 1] + M->u[3 * a + 1]),
                    1e3 * (m->X[3 * a + 2] + M->u[3 * a + 2]));
    if (fclose(f))
        return bct_error_set(err, "%s: write failed: %s", path, strerror(errno));
    return 0;
}
