/* tetvr's C API over TetGen 1.5 (Debian libtet1.5-dev). No C++ exception crosses it.
 * Memory returned in TetvrTetgenOutput belongs to the shim: release it with tetvr_tetgen_free. */
#ifndef TETVR_TETGEN_SHIM_H
#define TETVR_TETGEN_SHIM_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int n_points;
    double *points;          /* 3 x n_points */
    int n_point_attributes;
    double *point_attributes; /* n_point_attributes x n_points, interpolated at new points */
    int n_tets;
    int *tets;               /* 4 x n_tets, 0-based, positively oriented */
} TetvrTetgenOutput;

/* Status codes: 0 success; TetGen's own 1 out of memory, 2 internal error, 3 self-intersection,
 * 4 tiny feature, 5 close facets, 10 input error; -1 any other C++ exception. */
int tetvr_tetgen_run(const char *switches,
                     const double *points, int n_points,
                     const double *point_attributes, int n_point_attributes,
                     const int *triangles, int n_triangles,
                     TetvrTetgenOutput *out);

void tetvr_tetgen_free(TetvrTetgenOutput *out);

#ifdef __cplusplus
}
#endif
#endif
