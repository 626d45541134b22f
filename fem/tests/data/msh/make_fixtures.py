#!/usr/bin/env python3
"""Regenerate the Gmsh reader fixtures in this folder.

    cd fem/tests/data/msh && python3 make_fixtures.py

Needs the `gmsh` Python package (pip install gmsh; made with 4.15.2) and
numpy.  Every `<name>.msh` gets a `<name>.expected.json` computed from the
gmsh API after meshing (see meshes/msh_expected.py), then cross-checked
against the written file by an independent small Python reader.  The
malformed `bad_*` files are derived from the good ones by text/byte edits,
each with a `<name>.expected.json` naming the problem and where it is.
Output is deterministic for a given Gmsh version.
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "..", "meshes"))

import gmsh  # noqa: E402
import numpy as np  # noqa: E402
from msh_expected import cross_check, expected_from_model, write_json  # noqa: E402

ENC = {  # suffix -> (MshFileVersion, Binary)
    "v22_ascii": (2.2, 0),
    "v22_bin": (2.2, 1),
    "v41_ascii": (4.1, 0),
    "v41_bin": (4.1, 1),
}


def start(name):
    gmsh.initialize(["-noenv"])
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.add(name)


def write(base, enc, save_all=0, note=""):
    ver, binary = ENC[enc]
    gmsh.option.setNumber("Mesh.MshFileVersion", ver)
    gmsh.option.setNumber("Mesh.Binary", binary)
    gmsh.option.setNumber("Mesh.SaveAll", save_all)
    fname = "%s_%s.msh" % (base, enc)
    path = os.path.join(HERE, fname)
    gmsh.write(path)
    exp = expected_from_model(gmsh, fname, ver, binary, save_all, note)
    exp["file_size_bytes"] = os.path.getsize(path)
    cross_check(exp, path)
    write_json(os.path.join(HERE, fname[:-4] + ".expected.json"), exp)
    print("%-34s %7d B  nodes %5d  elements %5d  %s" % (
        fname, exp["file_size_bytes"], exp["num_nodes"], exp["num_elements"], exp["elements_by_type"]))
    return exp


def plate_geometry(size=0.1):
    """1.5 x 0.6 plate in the XY plane: left part (x<1) with a hole of
    radius 0.1, meshed in triangles; right part (x>1) recombined into quads.
    Returns dict of entity tags."""
    occ = gmsh.model.occ
    r = occ.addRectangle(0, 0, 0, 1.0, 0.6)
    d = occ.addDisk(0.3, 0.3, 0, 0.1, 0.1)
    cut, _ = occ.cut([(2, r)], [(2, d)])
    r2 = occ.addRectangle(1.0, 0, 0, 0.5, 0.6)
    occ.fragment(cut, [(2, r2)])
    occ.synchronize()
    ents = {}
    for dim, tag in gmsh.model.getEntities(2):
        x, y, z = occ.getCenterOfMass(dim, tag)
        ents["tri" if x < 1 else "quad"] = tag
    for dim, tag in gmsh.model.getEntities(1):
        bb = gmsh.model.getBoundingBox(dim, tag)
        if abs(bb[0]) < 1e-6 and abs(bb[3]) < 1e-6:
            ents["left_edge"] = tag
        elif abs(bb[0] - 1) < 1e-6 and abs(bb[3] - 1) < 1e-6:
            ents["interface"] = tag
        elif abs(bb[0] - 1.5) < 1e-6 and abs(bb[3] - 1.5) < 1e-6:
            ents["right_edge"] = tag
        elif bb[0] > 0.15 and bb[3] < 0.45:
            ents["hole"] = tag
    for dim, tag in gmsh.model.getEntities(0):
        x, y, z = gmsh.model.getValue(0, tag, [])
        if abs(x) < 1e-9 and abs(y) < 1e-9:
            ents["corner"] = tag
        if abs(x - 1.5) < 1e-9 and abs(y - 0.6) < 1e-9:
            ents["tip"] = tag
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.model.mesh.setRecombine(2, ents["quad"])
    return ents


def plate_groups(ents):
    g = gmsh.model.addPhysicalGroup
    g(2, [ents["tri"]], tag=1, name="plate_tri")
    g(2, [ents["quad"]], tag=2, name="plate_quad")
    g(1, [ents["left_edge"]], tag=11, name="clamped")
    g(1, [ents["hole"]], tag=12, name="hole")
    g(1, [ents["interface"]], tag=13, name="interface")
    g(0, [ents["corner"]], tag=21, name="corner")
    g(0, [ents["tip"]], tag=22, name="tip")


# ---------------------------------------------------------------- fixtures

def fx_plate():
    start("plate")
    ents = plate_geometry()
    plate_groups(ents)
    gmsh.model.mesh.generate(2)
    for enc in ENC:
        write("plate", enc, note="plate with hole: triangles (plate_tri) + quads (plate_quad); "
              "nodes on 'interface' are also in plate_tri and plate_quad; 'corner' is also in 'clamped'")
    gmsh.finalize()


def fx_box_tet():
    start("box_tet")
    occ = gmsh.model.occ
    occ.addBox(0, 0, 0, 0.2, 0.1, 0.1)
    occ.synchronize()
    surf = {}
    for dim, tag in gmsh.model.getEntities(2):
        c = occ.getCenterOfMass(dim, tag)
        if abs(c[2]) < 1e-9:
            surf["bottom"] = tag
        if abs(c[2] - 0.1) < 1e-9:
            surf["top"] = tag
    g = gmsh.model.addPhysicalGroup
    g(3, [1], tag=1, name="solid")
    g(2, [surf["bottom"]], tag=2, name="bottom")
    g(2, [surf["top"]], tag=3, name="top")
    g(1, [1], tag=4, name="edge")
    g(0, [1], tag=5, name="origin")
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.04)
    gmsh.model.mesh.generate(3)
    for enc in ("v41_ascii", "v22_ascii"):
        write("box_tet", enc, note="3D box: tetrahedra (type 4) in 'solid' plus triangles, lines, points")
    gmsh.finalize()


def fx_plate_o2():
    start("plate_o2")
    ents = plate_geometry(size=0.15)
    plate_groups(ents)
    gmsh.model.mesh.generate(2)
    gmsh.model.mesh.setOrder(2)
    for enc in ("v41_ascii", "v22_ascii"):
        write("plate_o2", enc, note="second order: 6-node triangles (9), 9-node quads (10), "
              "3-node lines (8); only the points (15) are a first-order type")
    gmsh.finalize()


def fx_prism():
    start("prism")
    occ = gmsh.model.occ
    occ.addRectangle(0, 0, 0, 0.1, 0.1)
    occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.03)
    ext = occ.extrude([(2, 1)], 0, 0, 0.05, numElements=[2], recombine=True)
    occ.synchronize()
    vol = [t for d, t in ext if d == 3]
    top = ext[0][1]
    sides = [t for d, t in ext[2:] if d == 2]
    g = gmsh.model.addPhysicalGroup
    g(3, vol, tag=1, name="solid")
    g(2, [1], tag=2, name="bottom")
    g(2, [top], tag=3, name="top")
    g(2, sides, tag=4, name="sides")
    g(1, [1], tag=5, name="edge")
    gmsh.model.mesh.generate(3)
    for enc in ("v41_ascii", "v22_ascii"):
        write("prism", enc, note="extruded layer: prisms (type 6) in 'solid', triangles on bottom/top, "
              "quads on the sides")
    gmsh.finalize()


def fx_renumbered():
    start("renumbered")
    ents = plate_geometry(size=0.15)
    plate_groups(ents)
    gmsh.model.mesh.generate(2)
    rng = np.random.default_rng(20261214)
    tags, _, _ = gmsh.model.mesh.getNodes()
    perm = rng.permutation(len(tags))
    new = 1000 + 7 * perm  # sparse (gaps of 7) and unordered inside every block
    gmsh.model.mesh.renumberNodes(list(tags), [int(v) for v in new])
    etypes, etags, _ = gmsh.model.mesh.getElements()
    allel = np.concatenate(etags)
    eperm = rng.permutation(len(allel))
    gmsh.model.mesh.renumberElements(list(allel), [int(v) for v in 500 + 3 * eperm])
    write("renumbered", "v41_ascii", note="node tags 1000+7k in random order (sparse, unordered); "
          "element tags 500+3k in random order")
    gmsh.finalize()


def fx_multiphys():
    start("multiphys")
    ents = plate_geometry()
    g = gmsh.model.addPhysicalGroup
    g(2, [ents["tri"]], tag=1, name="plate_tri")
    g(2, [ents["quad"]], tag=2, name="plate_quad")
    g(2, [ents["tri"], ents["quad"]], tag=3, name="shell_all")      # both surfaces again
    g(2, [ents["quad"]], tag=4, name="thick_panel")                # quad surface: 3 groups
    g(1, [ents["hole"]], tag=11, name="hole")
    g(1, [ents["hole"], ents["left_edge"]], tag=12, name="edges")  # hole curve in 2 groups
    g(0, [ents["corner"]], tag=21, name="corner")
    gmsh.model.mesh.generate(2)
    note = ("entities with several physical tags: surface 'quad' in plate_quad, shell_all, thick_panel; "
            "surface 'tri' in plate_tri, shell_all; curve 'hole' in hole, edges")
    for enc in ("v41_ascii", "v41_bin"):
        write("multiphys", enc, note=note)
    write("multiphys", "v22_ascii", note=note + ". MSH 2.2: each element is written once per "
          "physical tag (duplicated lines with the same nodes and different element tags)")
    gmsh.finalize()


def fx_saveall():
    for sa in (0, 1):
        start("saveall")
        ents = plate_geometry()
        g = gmsh.model.addPhysicalGroup
        g(2, [ents["tri"]], tag=1, name="plate_tri")  # 'quad' surface has no group
        g(1, [ents["hole"]], tag=12, name="hole")
        g(0, [ents["tip"]], tag=22, name="tip")       # point of the unphysical surface
        gmsh.model.mesh.generate(2)
        note = ("only plate_tri, hole, tip are physical; the quad surface is not. SaveAll=%d: %s" %
                (sa, "every element written (entities without group have 0 physical tags; "
                 "2.2 writes physical tag 0)" if sa else
                 "only elements of physical entities and the nodes they need are written"))
        for enc in ("v41_ascii", "v22_ascii"):
            ver, b = ENC[enc]
            gmsh.option.setNumber("Mesh.MshFileVersion", ver)
            gmsh.option.setNumber("Mesh.Binary", b)
            gmsh.option.setNumber("Mesh.SaveAll", sa)
            base = "saveall%d" % sa
            write(base, enc, save_all=sa, note=note)
        gmsh.finalize()


# ---------------------------------------------------------------- malformed

def lines_of(fname):
    with open(os.path.join(HERE, fname), "rb") as f:
        return f.read().split(b"\n")


def put(fname, data, meta):
    with open(os.path.join(HERE, fname), "wb") as f:
        f.write(data)
    meta = dict(meta)
    meta["file"] = fname
    meta["file_size_bytes"] = len(data)
    meta["line_numbering"] = "1-based text lines; byte offsets 0-based from the start of the file"
    write_json(os.path.join(HERE, fname[:-4] + ".expected.json"), meta)
    print("%-34s %7d B  %s" % (fname, len(data), meta["kind"]))


def index_of(lines, text, start=0):
    for i in range(start, len(lines)):
        if lines[i].strip() == text:
            return i
    raise KeyError(text)


def fx_malformed():
    src = "plate_v41_ascii.msh"
    L = lines_of(src)
    i_nodes = index_of(L, b"$Nodes")
    i_endn = index_of(L, b"$EndNodes")

    # 1. truncated inside $Nodes: keep lines up to the middle of the section,
    #    the last kept line is a coordinate line cut after its 2nd number.
    i_cut = None
    for i in range((i_nodes + i_endn) // 2, i_endn):
        if len(L[i].split()) == 3 and b"." in L[i]:
            i_cut = i
            break
    parts = L[i_cut].split()
    cut_line = parts[0] + b" " + parts[1]
    data = b"\n".join(L[:i_cut] + [cut_line])  # no final newline
    put("bad_truncated_nodes_v41_ascii.msh", data, {
        "derived_from": src, "kind": "unexpected_eof", "section": "$Nodes",
        "line": i_cut + 1, "accept_lines": [i_cut + 1, i_cut + 2],
        "expected": "third coordinate (number) of a node", "found": "end of file",
        "description": "file cut in the middle of $Nodes; the last line holds only 2 of 3 coordinates "
                       "and there is no $EndNodes"})

    # 2. wrong count: the last element block announces one element more than it has
    i_el = index_of(L, b"$Elements")
    i_endel = index_of(L, b"$EndElements")
    hdr = i_el + 2
    last_hdr = None
    while hdr < i_endel:
        ed, et, ty, n = (int(v) for v in L[hdr].split())
        last_hdr = hdr
        hdr += n + 1
    ed, et, ty, n = (int(v) for v in L[last_hdr].split())
    M = list(L)
    M[last_hdr] = b"%d %d %d %d" % (ed, et, ty, n + 1)
    put("bad_count_elements_v41_ascii.msh", b"\n".join(M), {
        "derived_from": src, "kind": "wrong_count", "section": "$Elements",
        "line": i_endel + 1, "accept_lines": [i_el + 2, i_endel + 1],
        "count_line": last_hdr + 1, "section_header_line": i_el + 2,
        "expected": "element line (integer tag) #%d of the block declared at line %d" % (n + 1, last_hdr + 1),
        "found": "$EndElements",
        "description": "last entity block of $Elements says %d elements, has %d; the reader meets "
                       "$EndElements where an element should be" % (n + 1, n)})

    # 3. bad number token in a node coordinate at a known line
    i_bad = None
    for i in range(i_nodes + 3, i_endn):
        if len(L[i].split()) == 3 and b"." in L[i].split()[0]:
            i_bad = i
            break
    M = list(L)
    toks = M[i_bad].split()
    bad_tok = b"0.2.5e"
    M[i_bad] = b" ".join([bad_tok] + toks[1:])
    put("bad_number_nodes_v41_ascii.msh", b"\n".join(M), {
        "derived_from": src, "kind": "bad_number", "section": "$Nodes",
        "line": i_bad + 1, "accept_lines": [i_bad + 1, i_bad + 1], "token": bad_tok.decode(),
        "expected": "floating-point x coordinate", "found": bad_tok.decode(),
        "description": "first coordinate of a node replaced by the token '%s'" % bad_tok.decode()})

    # 4. missing $EndElements (2.2 ASCII): file ends right after the last element
    src22 = "plate_v22_ascii.msh"
    L2 = lines_of(src22)
    j = index_of(L2, b"$EndElements")
    data = b"\n".join(L2[:j]) + b"\n"
    put("bad_missing_endelements_v22_ascii.msh", data, {
        "derived_from": src22, "kind": "missing_section_end", "section": "$Elements",
        "line": j + 1, "accept_lines": [j, j + 1],
        "expected": "$EndElements", "found": "end of file",
        "description": "the $EndElements line (and everything after it) is removed; the file ends "
                       "with a newline after the last element line %d" % j})

    # 5. binary 4.1 truncated in the middle of a node block's coordinates
    srcb = "plate_v41_bin.msh"
    with open(os.path.join(HERE, srcb), "rb") as f:
        B = f.read()
    p = B.index(b"$Nodes\n") + len(b"$Nodes\n")
    import struct
    nblk, nn, mn, mx = struct.unpack_from("<4Q", B, p)
    p += 32
    blocks = []
    for _ in range(nblk):
        ed, et, par, n = struct.unpack_from("<iiiQ", B, p)
        start_hdr = p
        p += 20
        tags_at = p
        p += 8 * n
        xyz_at = p
        p += 8 * n * (3 + (ed if par else 0))
        blocks.append((start_hdr, tags_at, xyz_at, p, ed, et, n))
    big = max(blocks, key=lambda b: b[6])
    start_hdr, tags_at, xyz_at, end_at, ed, et, n = big
    cut = xyz_at + 8 * (3 * (n // 2)) + 12  # inside a node's coordinates, mid-double
    put("bad_truncated_nodes_v41_bin.msh", B[:cut], {
        "derived_from": srcb, "kind": "unexpected_eof", "section": "$Nodes",
        "byte_offset": cut, "accept_byte_offsets": [xyz_at, cut],
        "block_header_offset": start_hdr, "block_tags_offset": tags_at, "block_coords_offset": xyz_at,
        "block": {"entity_dim": ed, "entity_tag": et, "num_nodes": n},
        "expected": "%d bytes of coordinates (3 doubles x %d nodes) from offset %d" % (24 * n, n, xyz_at),
        "found": "end of file at byte %d (file length)" % cut,
        "description": "4.1 binary file cut inside the coordinate array of its largest node block, "
                       "in the middle of a double; a reader reporting the offset of the failed read "
                       "gives a value in accept_byte_offsets (start of the array .. file length)"})


def main():
    for f in os.listdir(HERE):
        if f.endswith(".msh") or f.endswith(".expected.json"):
            os.remove(os.path.join(HERE, f))
    fx_plate()
    fx_box_tet()
    fx_plate_o2()
    fx_prism()
    fx_renumbered()
    fx_multiphys()
    fx_saveall()
    fx_malformed()


if __name__ == "__main__":
    main()
