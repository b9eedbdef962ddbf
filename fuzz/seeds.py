"""Write the fuzz targets' seed corpora (fuzz/corpus/<target>/seed-*): a cube of five tets with a point
field and a cell field in every layout each reader handles (Exodus: the fixtures of fixtures/exodus.py), each file a few hundred bytes so that the
fuzzer's mutations reach every branch quickly. Plain Python 3, no packages:

    python3 fuzz/seeds.py

The small files of fixtures/malformed/ are added to their format's corpus too."""
import base64, json, os, shutil, struct, zlib

ROOT = os.path.dirname(os.path.abspath(__file__))
P = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1), (1, 1, 1)]
T = [(0, 1, 3, 5), (0, 3, 2, 6), (0, 5, 4, 6), (3, 5, 6, 7), (0, 3, 5, 6)]
F = [float(x + 2 * y + 3 * z) for x, y, z in P]
C = [float(i) for i in range(len(T))]


def write(target, name, data):
    d = os.path.join(ROOT, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def vtu_array(name, ty, values, comps, mode, header):
    fmt = {"Float64": "d", "Float32": "f", "Int32": "i", "Int64": "q", "UInt8": "B"}[ty]
    raw = struct.pack("<%d%s" % (len(values), fmt), *values)
    attrs = f'type="{ty}" Name="{name}" NumberOfComponents="{comps}"'
    if mode == "ascii":
        return f'<DataArray {attrs} format="ascii">' + " ".join(str(v) for v in values) + "</DataArray>"
    h = "<I" if header == "UInt32" else "<Q"
    if mode == "zlib":
        packed = zlib.compress(raw)
        head = struct.pack(h, 1) + struct.pack(h, len(raw)) + struct.pack(h, len(raw)) + struct.pack(h, len(packed))
        body = base64.b64encode(head).decode() + base64.b64encode(packed).decode()
    else:
        body = base64.b64encode(struct.pack(h, len(raw)) + raw).decode()
    return f'<DataArray {attrs} format="binary">{body}</DataArray>'


def vtu(mode, header="UInt32"):
    comp = ' compressor="vtkZLibDataCompressor"' if mode == "zlib" else ""
    conn = [i for t in T for i in t]
    arr = lambda *a: vtu_array(*a, mode, header)
    return (f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="{header}"{comp}>\n'
            f'<UnstructuredGrid><Piece NumberOfPoints="{len(P)}" NumberOfCells="{len(T)}">\n'
            f'<PointData>{arr("f", "Float64", F, 1)}</PointData>\n<CellData>{arr("c", "Float32", C, 1)}</CellData>\n'
            f'<Points>{arr("Points", "Float64", [c for p in P for c in p], 3)}</Points>\n'
            f'<Cells>{arr("connectivity", "Int64", conn, 1)}{arr("offsets", "Int64", list(range(4, 4 * len(T) + 1, 4)), 1)}'
            f'{arr("types", "UInt8", [10] * len(T), 1)}</Cells>\n</Piece></UnstructuredGrid>\n</VTKFile>\n')


def vtu_appended():
    blocks, arrays, offset = b"", [], 0
    def add(name, ty, fmt, values, comps):
        nonlocal blocks, offset
        raw = struct.pack("<%d%s" % (len(values), fmt), *values)
        arrays.append(f'<DataArray type="{ty}" Name="{name}" NumberOfComponents="{comps}" format="appended" offset="{offset}"/>')
        blocks += struct.pack("<I", len(raw)) + raw
        offset = len(blocks)
    add("f", "Float64", "d", F, 1)
    add("Points", "Float32", "f", [c for p in P for c in p], 3)
    add("connectivity", "Int32", "i", [i for t in T for i in t], 1)
    add("offsets", "Int32", "i", list(range(4, 4 * len(T) + 1, 4)), 1)
    add("types", "UInt8", "B", [10] * len(T), 1)
    a = arrays
    head = (f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt32">\n'
            f'<UnstructuredGrid><Piece NumberOfPoints="{len(P)}" NumberOfCells="{len(T)}">\n<PointData>{a[0]}</PointData>\n'
            f'<Points>{a[1]}</Points>\n<Cells>{a[2]}{a[3]}{a[4]}</Cells>\n</Piece></UnstructuredGrid>\n<AppendedData encoding="raw">_')
    return head.encode() + blocks + b"</AppendedData>\n</VTKFile>\n"


def vtk(version, binary):
    out = [f"# vtk DataFile Version {version}\ncube\n{'BINARY' if binary else 'ASCII'}\nDATASET UNSTRUCTURED_GRID\n".encode()]
    def nums(fmt, values):
        if binary:
            return struct.pack(">%d%s" % (len(values), fmt), *values) + b"\n"
        return (" ".join(str(v) for v in values) + "\n").encode()
    out.append(f"POINTS {len(P)} double\n".encode() + nums("d", [c for p in P for c in p]))
    if version == "5.1":
        out.append(f"CELLS {len(T) + 1} {4 * len(T)}\nOFFSETS vtktypeint64\n".encode() + nums("q", list(range(0, 4 * len(T) + 1, 4))))
        out.append(b"CONNECTIVITY vtktypeint64\n" + nums("q", [i for t in T for i in t]))
    else:
        out.append(f"CELLS {len(T)} {5 * len(T)}\n".encode() + nums("i", [v for t in T for v in (4,) + t]))
    out.append(f"CELL_TYPES {len(T)}\n".encode() + nums("i", [10] * len(T)))
    out.append(f"POINT_DATA {len(P)}\nSCALARS f double 1\nLOOKUP_TABLE default\n".encode() + nums("d", F))
    out.append(f"CELL_DATA {len(T)}\nSCALARS c float 1\nLOOKUP_TABLE default\n".encode() + nums("f", C))
    return b"".join(out)


def msh(binary):
    s = [b"$MeshFormat\n4.1 %d 8\n" % binary]
    if binary:
        s.append(struct.pack("<i", 1) + b"\n")
    s.append(b"$EndMeshFormat\n$Nodes\n")
    if binary:
        s.append(struct.pack("<4Q", 1, len(P), 1, len(P)) + struct.pack("<iiiQ", 3, 1, 0, len(P)))
        s.append(struct.pack("<%dQ" % len(P), *range(1, len(P) + 1)) + b"".join(struct.pack("<3d", *p) for p in P) + b"\n")
    else:
        s.append(b"1 %d 1 %d\n3 1 0 %d\n" % (len(P), len(P), len(P)))
        s.append(b"".join(b"%d\n" % (i + 1) for i in range(len(P))) + b"".join(b"%g %g %g\n" % p for p in P))
    s.append(b"$EndNodes\n$Elements\n")
    if binary:
        s.append(struct.pack("<4Q", 1, len(T), 1, len(T)) + struct.pack("<iiiQ", 3, 1, 4, len(T)))
        s.append(b"".join(struct.pack("<5Q", i + 1, *[v + 1 for v in t]) for i, t in enumerate(T)) + b"\n")
    else:
        s.append(b"1 %d 1 %d\n3 1 4 %d\n" % (len(T), len(T), len(T)))
        s.append(b"".join(b"%d %d %d %d %d\n" % ((i + 1,) + tuple(v + 1 for v in t)) for i, t in enumerate(T)))
    s.append(b"$EndElements\n$NodeData\n1\n\"f\"\n1\n0.0\n3\n0\n1\n%d\n" % len(P))
    if binary:
        s.append(b"".join(struct.pack("<id", i + 1, f) for i, f in enumerate(F)) + b"\n$EndNodeData\n")
    else:
        s.append(b"".join(b"%d %g\n" % (i + 1, f) for i, f in enumerate(F)) + b"$EndNodeData\n")
    return b"".join(s)


def surfaces():
    tris = [(0, 1, 3), (0, 3, 2), (4, 7, 5), (4, 6, 7), (0, 5, 1), (0, 4, 5), (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    stl = "solid cube\n" + "".join("facet normal 0 0 0\nouter loop\n" + "".join("vertex %g %g %g\n" % P[i] for i in t) + "endloop\nendfacet\n" for t in tris) + "endsolid cube\n"
    write("stl", "ascii.stl", stl)
    write("stl", "binary.stl", b"\0" * 80 + struct.pack("<I", len(tris)) + b"".join(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *P[i]) for i in t) + b"\0\0" for t in tris))
    write("obj", "cube.obj", "".join("v %g %g %g\n" % p for p in P) + "".join("f %d %d %d\n" % tuple(i + 1 for i in t) for t in tris) + "f 1 2 4 3\n")
    head = "ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
    write("ply", "ascii.ply", head % ("ascii", len(P), len(tris)) + "".join("%g %g %g\n" % p for p in P) + "".join("3 %d %d %d\n" % t for t in tris))
    write("ply", "binary.ply", (head % ("binary_little_endian", len(P), len(tris))).encode() + b"".join(struct.pack("<3f", *p) for p in P) + b"".join(struct.pack("<B3i", 3, *t) for t in tris))
    write("off", "cube.off", "OFF\n# a cube\n%d %d 0\n" % (len(P), len(tris) + 1) + "".join("%g %g %g\n" % p for p in P) + "".join("3 %d %d %d\n" % t for t in tris) + "4 0 1 3 2 255 0 0\n")


def main():
    for mode, header in [("ascii", "UInt32"), ("base64", "UInt32"), ("base64", "UInt64"), ("zlib", "UInt32"), ("zlib", "UInt64")]:
        write("vtu", f"{mode}-{header}.vtu", vtu(mode, header))
    write("vtu", "appended.vtu", vtu_appended())
    for version in ["4.2", "5.1"]:
        for binary in [False, True]:
            write("vtk", f"{version}-{'binary' if binary else 'ascii'}.vtk", vtk(version, binary))
    write("msh", "ascii.msh", msh(0))
    write("msh", "binary.msh", msh(1))
    node = "%d 3 1 0\n" % len(P) + "".join("%d %g %g %g %g\n" % ((i,) + p + (F[i],)) for i, p in enumerate(P))
    ele = "%d 4 1\n" % len(T) + "".join("%d %d %d %d %d %g\n" % ((i,) + t + (C[i],)) for i, t in enumerate(T))
    write("tetgen", "cube", node + "\0" + ele)
    write("pvtu", "two-pieces.pvtu", '<?xml version="1.0"?>\n<VTKFile type="PUnstructuredGrid" version="1.0">\n<PUnstructuredGrid GhostLevel="0">\n'
          '<PPointData><PDataArray type="Float64" Name="f"/><PDataArray type="Int64" Name="GlobalIds"/></PPointData>\n'
          '<PPoints><PDataArray type="Float64" NumberOfComponents="3"/></PPoints>\n<Piece Source="a_0.vtu"/>\n<Piece Source="a_1.vtu"/>\n</PUnstructuredGrid>\n</VTKFile>\n')
    # Exodus: the netCDF-3 fixtures fixtures/exodus.py writes with ncgen (several blocks, steps, both layouts).
    exodus = os.path.join(ROOT, "..", "fixtures", "exodus")
    for name, seed in [("blocks.classic.exo", "blocks-classic"), ("blocks.64bit.exo", "blocks-64bit"), ("blocks.cdf5.exo", "blocks-cdf5"), ("old_layout.exo", "old-layout")]:
        with open(os.path.join(exodus, name), "rb") as f:
            write("exodus", seed, f.read())
    # OpenFOAM: a case's points, faces, owner, neighbour, boundary and a field, joined by the separator
    # tetvr::io::openfoam::FILE_SEPARATOR (fixtures/openfoam.py's polyhedral case, ASCII and binary).
    for case, seed in [("poly", "poly-ascii"), ("poly-binary", "poly-binary")]:
        base = os.path.join(ROOT, "..", "fixtures", "openfoam", case)
        files = [os.path.join(base, "constant", "polyMesh", n) for n in ("points", "faces", "owner", "neighbour", "boundary")] + [os.path.join(base, "0", "p")]
        write("openfoam", seed, b"\0\x01\x02\x03\0".join(open(f, "rb").read() for f in files))
    # EnSight: the .case, its geometry and its variable files (step 0) of fixtures/ensight.py, so joined.
    for form in ("ascii", "binary"):
        base = os.path.join(ROOT, "..", "fixtures", "ensight", form)
        files = ["fixture.case", "fixture.geo", "temperature.0000", "velocity.0000", "pressure.0000"]
        write("ensight", form, b"\0\x01\x02\x03\0".join(open(os.path.join(base, f), "rb").read() for f in files))
    # CGNS: the ADF and HDF5 files fixtures/cgns/write_fixtures.c writes with the CGNS library.
    for flavour in ("adf", "hdf5"):
        with open(os.path.join(ROOT, "..", "fixtures", "cgns", f"zones.{flavour}.cgns"), "rb") as f:
            write("cgns", flavour, f.read())
    surfaces()
    write("points_csv", "samples.csv", "x,y,z,p\n" + "".join("%g, %g, %g, %g\n" % (p + (F[i],)) for i, p in enumerate(P)))
    write("colormap_json", "preset.json", json.dumps([{"Name": "cube", "ColorSpace": "RGB", "RGBPoints": [0, 0, 0, 1, 0.5, 1, 1, 1, 1, 1, 0, 0], "Points": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}]))
    write("colormap_json", "object.json", json.dumps({"RGBPoints": [-1, 0.2, 0.3, 0.4, 2, 0.9, 0.8, 0.1]}))
    malformed = os.path.join(ROOT, "..", "fixtures", "malformed")
    kinds = {"vtu": "vtu", "vtk": "vtk", "msh": "msh"}
    for name in sorted(os.listdir(malformed)):
        ext = name.rsplit(".", 1)[-1]
        path = os.path.join(malformed, name)
        if ext in kinds and os.path.getsize(path) <= 8192:
            shutil.copy(path, os.path.join(ROOT, "corpus", kinds[ext], "malformed-" + name))


main()
