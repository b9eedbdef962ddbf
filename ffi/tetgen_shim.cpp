// tetvr's shim over TetGen. TetGen's pitfalls, each handled here or on the Rust side:
// - on an error the library frees its memory, throws, and tetgenio's destructor frees it again: see
//   tetgen_terminate.cpp, which replaces terminatetetgen() with a version that only throws;
// - tetgenio's destructor delete[]s its arrays: inputs are copied into new[] memory;
// - without 'Q' it prints to C stdout: the Rust side always passes Q;
// - not thread-safe, asserts on flat input, "succeeds" with 0 tets on open surfaces: the Rust wrapper
//   serialises calls, checks the bounding box first and treats 0 tets as an error.
#define TETLIBRARY
#include <tetgen.h>

#include <cstring>
#include <new>

#include "tetgen_shim.h"

extern "C" void tetvr_tetgen_keep_terminate();

template <typename T>
static T *copy_array(const T *src, size_t n) {
    T *dst = new T[n];
    std::memcpy(dst, src, n * sizeof(T));
    return dst;
}

extern "C" int tetvr_tetgen_run(const char *switches, const double *points, int n_points,
                                const double *point_attributes, int n_point_attributes,
                                const int *triangles, int n_triangles, TetvrTetgenOutput *out) {
    tetvr_tetgen_keep_terminate();
    std::memset(out, 0, sizeof(*out));
    try {
        tetgenio in, result;
        in.firstnumber = 0;
        in.numberofpoints = n_points;
        in.pointlist = copy_array(points, 3 * (size_t)n_points);
        if (n_point_attributes > 0) {
            in.numberofpointattributes = n_point_attributes;
            in.pointattributelist = copy_array(point_attributes, (size_t)n_point_attributes * n_points);
        }
        if (n_triangles > 0) {
            in.numberoffacets = n_triangles;
            in.facetlist = new tetgenio::facet[n_triangles];
            in.facetmarkerlist = new int[n_triangles];
            for (int i = 0; i < n_triangles; ++i) {
                tetgenio::facet &f = in.facetlist[i];
                f.numberofpolygons = 1;
                f.polygonlist = new tetgenio::polygon[1];
                f.numberofholes = 0;
                f.holelist = nullptr;
                f.polygonlist[0].numberofvertices = 3;
                f.polygonlist[0].vertexlist = copy_array(triangles + 3 * (size_t)i, 3);
                in.facetmarkerlist[i] = 1;
            }
        }
        tetrahedralize(const_cast<char *>(switches), &in, &result);

        out->n_points = result.numberofpoints;
        out->points = new double[3 * (size_t)result.numberofpoints];
        std::memcpy(out->points, result.pointlist, 3 * (size_t)result.numberofpoints * sizeof(double));
        out->n_point_attributes = result.numberofpointattributes;
        if (result.numberofpointattributes > 0) {
            size_t n = (size_t)result.numberofpointattributes * result.numberofpoints;
            out->point_attributes = new double[n];
            std::memcpy(out->point_attributes, result.pointattributelist, n * sizeof(double));
        }
        if (result.numberofcorners != 4 && result.numberoftetrahedra > 0) {
            tetvr_tetgen_free(out);
            return 10;
        }
        out->n_tets = result.numberoftetrahedra;
        out->tets = new int[4 * (size_t)result.numberoftetrahedra];
        std::memcpy(out->tets, result.tetrahedronlist, 4 * (size_t)result.numberoftetrahedra * sizeof(int));
        return 0;
    } catch (int code) {
        tetvr_tetgen_free(out);
        return code == 0 ? -1 : code;
    } catch (const std::bad_alloc &) {
        tetvr_tetgen_free(out);
        return 1;
    } catch (...) {
        tetvr_tetgen_free(out);
        return -1;
    }
}

extern "C" void tetvr_tetgen_free(TetvrTetgenOutput *out) {
    delete[] out->points;
    delete[] out->point_attributes;
    delete[] out->tets;
    std::memset(out, 0, sizeof(*out));
}
