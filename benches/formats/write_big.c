/* The big meshes of benches/formats.sh, written with each format's own library: an N x N x N grid of
 * unit hexahedra (N^3 cells, (N+1)^3 points) with one point scalar `p` = x + 2y + 3z, as
 *   exodus: an Exodus II file through libnetcdf (netCDF-3 64-bit offset, one HEX8 block, one step;
 *           `netcdf4` instead of `exodus`: the netCDF-4/HDF5 flavour),
 *   cgns:   a CGNS file (HDF5) through libcgns (one unstructured zone, HEXA_8, a Vertex solution).
 *
 *   cc benches/formats/write_big.c -lnetcdf -lcgns -o write_big && ./write_big exodus N out.exo
 */
#include <cgnslib.h>
#include <netcdf.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NC(call) do { int e_ = (call); if (e_) { fprintf(stderr, "%s:%d: %s\n", __FILE__, __LINE__, nc_strerror(e_)); exit(1); } } while (0)
#define CG(call) do { if ((call) != CG_OK) { fprintf(stderr, "%s:%d: %s\n", __FILE__, __LINE__, cg_get_error()); exit(1); } } while (0)

static long n;

static long point(long i, long j, long k) { return i + (n + 1) * (j + (n + 1) * k); }

/* Corner c (0..7, HEX8 order) of cell (i, j, k), 1-based. */
static long corner(long i, long j, long k, int c) {
    static const int di[] = {0, 1, 1, 0, 0, 1, 1, 0}, dj[] = {0, 0, 1, 1, 0, 0, 1, 1}, dk[] = {0, 0, 0, 0, 1, 1, 1, 1};
    return point(i + di[c], j + dj[c], k + dk[c]) + 1;
}

/* Every cell's 8 corners (1-based, HEX8 order), cell by cell in i-fastest order. */
static long *connectivity(void) {
    long *out = malloc(n * n * n * 8 * sizeof *out), e = 0;
    for (long k = 0; k < n; k++)
        for (long j = 0; j < n; j++)
            for (long i = 0; i < n; i++)
                for (int c = 0; c < 8; c++) out[e++] = corner(i, j, k, c);
    return out;
}

static void coordinates(double *x, double *y, double *z, double *p) {
    for (long k = 0; k <= n; k++)
        for (long j = 0; j <= n; j++)
            for (long i = 0; i <= n; i++) {
                long q = point(i, j, k);
                x[q] = i; y[q] = j; z[q] = k;
                p[q] = i + 2.0 * j + 3.0 * k;
            }
}

static void exodus(const char *path, int netcdf4) {
    long points = (n + 1) * (n + 1) * (n + 1), cells = n * n * n;
    int id, d_nodes, d_elem, d_blk, d_in, d_per, d_time, d_dim, d_len, d_nvar;
    NC(nc_create(path, netcdf4 ? NC_NETCDF4 : NC_64BIT_OFFSET, &id));
    NC(nc_def_dim(id, "len_name", 33, &d_len));
    NC(nc_def_dim(id, "time_step", NC_UNLIMITED, &d_time));
    NC(nc_def_dim(id, "num_dim", 3, &d_dim));
    NC(nc_def_dim(id, "num_nodes", points, &d_nodes));
    NC(nc_def_dim(id, "num_elem", cells, &d_elem));
    NC(nc_def_dim(id, "num_el_blk", 1, &d_blk));
    NC(nc_def_dim(id, "num_el_in_blk1", cells, &d_in));
    NC(nc_def_dim(id, "num_nod_per_el1", 8, &d_per));
    NC(nc_def_dim(id, "num_nod_var", 1, &d_nvar));
    int t_var, x_var, y_var, z_var, c_var, s_var, p_var, name_var, n_var;
    NC(nc_def_var(id, "time_whole", NC_DOUBLE, 1, &d_time, &t_var));
    NC(nc_def_var(id, "eb_status", NC_INT, 1, &d_blk, &s_var));
    NC(nc_def_var(id, "eb_prop1", NC_INT, 1, &d_blk, &p_var));
    NC(nc_put_att_text(id, p_var, "name", 2, "ID"));
    NC(nc_def_var(id, "coordx", NC_DOUBLE, 1, &d_nodes, &x_var));
    NC(nc_def_var(id, "coordy", NC_DOUBLE, 1, &d_nodes, &y_var));
    NC(nc_def_var(id, "coordz", NC_DOUBLE, 1, &d_nodes, &z_var));
    int dims[2] = {d_in, d_per};
    NC(nc_def_var(id, "connect1", NC_INT, 2, dims, &c_var));
    NC(nc_put_att_text(id, c_var, "elem_type", 4, "HEX8"));
    int names[2] = {d_nvar, d_len};
    NC(nc_def_var(id, "name_nod_var", NC_CHAR, 2, names, &name_var));
    int vals[2] = {d_time, d_nodes};
    NC(nc_def_var(id, "vals_nod_var1", NC_DOUBLE, 2, vals, &n_var));
    float version = 8.11f;
    int word = 8;
    NC(nc_put_att_float(id, NC_GLOBAL, "api_version", NC_FLOAT, 1, &version));
    NC(nc_put_att_float(id, NC_GLOBAL, "version", NC_FLOAT, 1, &version));
    NC(nc_put_att_int(id, NC_GLOBAL, "floating_point_word_size", NC_INT, 1, &word));
    /* The "large model" layout (coordx/y/z, vals_nod_varN): the Exodus library's readers look for it. */
    int large = 1;
    NC(nc_put_att_int(id, NC_GLOBAL, "file_size", NC_INT, 1, &large));
    NC(nc_enddef(id));
    double *x = malloc(points * sizeof *x), *y = malloc(points * sizeof *y), *z = malloc(points * sizeof *z), *p = malloc(points * sizeof *p);
    coordinates(x, y, z, p);
    NC(nc_put_var_double(id, x_var, x));
    NC(nc_put_var_double(id, y_var, y));
    NC(nc_put_var_double(id, z_var, z));
    int one = 1;
    NC(nc_put_var_int(id, s_var, &one));
    NC(nc_put_var_int(id, p_var, &one));
    long *all = connectivity();
    int *conn = malloc(cells * 8 * sizeof *conn);
    for (long e = 0; e < cells * 8; e++) conn[e] = (int)all[e];
    NC(nc_put_var_int(id, c_var, conn));
    char name[33] = "p";
    size_t start[2] = {0, 0}, count[2] = {1, 33};
    NC(nc_put_vara_text(id, name_var, start, count, name));
    double t = 0;
    size_t t0 = 0, t1 = 1;
    NC(nc_put_vara_double(id, t_var, &t0, &t1, &t));
    count[1] = points;
    NC(nc_put_vara_double(id, n_var, start, count, p));
    NC(nc_close(id));
}

static void cgns(const char *path) {
    long points = (n + 1) * (n + 1) * (n + 1), cells = n * n * n;
    int fn, B, Z, C, S, F;
    CG(cg_set_file_type(CG_FILE_HDF5));
    CG(cg_open(path, CG_MODE_WRITE, &fn));
    CG(cg_base_write(fn, "Base", 3, 3, &B));
    cgsize_t size[3] = {points, cells, 0};
    CG(cg_zone_write(fn, B, "grid", size, CGNS_ENUMV(Unstructured), &Z));
    double *x = malloc(points * sizeof *x), *y = malloc(points * sizeof *y), *z = malloc(points * sizeof *z), *p = malloc(points * sizeof *p);
    coordinates(x, y, z, p);
    CG(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateX", x, &C));
    CG(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateY", y, &C));
    CG(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateZ", z, &C));
    long *all = connectivity();
    cgsize_t *conn = malloc(cells * 8 * sizeof *conn);
    for (long e = 0; e < cells * 8; e++) conn[e] = (cgsize_t)all[e];
    CG(cg_section_write(fn, B, Z, "Hexes", CGNS_ENUMV(HEXA_8), 1, cells, 0, conn, &S));
    CG(cg_sol_write(fn, B, Z, "Nodes", CGNS_ENUMV(Vertex), &S));
    CG(cg_field_write(fn, B, Z, S, CGNS_ENUMV(RealDouble), "p", p, &F));
    CG(cg_close(fn));
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: write_big exodus|netcdf4|cgns N OUT\n");
        return 2;
    }
    n = atol(argv[2]);
    if (!strcmp(argv[1], "exodus")) exodus(argv[3], 0);
    else if (!strcmp(argv[1], "netcdf4")) exodus(argv[3], 1);
    else if (!strcmp(argv[1], "cgns")) cgns(argv[3]);
    else { fprintf(stderr, "unknown format %s\n", argv[1]); return 2; }
    return 0;
}
