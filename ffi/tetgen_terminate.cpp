// TetGen 1.5's terminatetetgen() (inline in tetgen.h) frees the mesh's memory before throwing; the
// caller's tetgenio destructors then free it again, a double free that crashes on any bad input
// (self-intersections, tiny features). The library calls it through the PLT, so this strong definition,
// linked into the executable and exported, replaces it with one that only throws. This file must not
// include tetgen.h, whose inline definition would clash.
class tetgenmesh;

void terminatetetgen(tetgenmesh *, int x) { throw x; }

// Referenced from the shim so the linker keeps this object.
extern "C" void tetvr_tetgen_keep_terminate() {}
