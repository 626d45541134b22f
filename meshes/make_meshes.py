#!/usr/bin/env python3
"""Regenerate the bundled cabinet meshes from cabinet.geo.

    cd meshes && python3 make_meshes.py

Needs the `gmsh` Python package (pip install gmsh; made with 4.15.2) and
numpy.  Each mesh size is made in its own Python process (the .geo parser
state of the gmsh library survives gmsh.finalize()), with the size
parameter passed as `-setnumber h VALUE`, exactly like

    gmsh cabinet.geo -setnumber h 0.0086 -2 -format msh41 -o cabinet_37k.msh

For every output `<name>.expected.json` is computed from the gmsh API after
meshing (msh_expected.py) and cross-checked against the written file.
"""
import gzip
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

# name -> mesh size h [m]
SIZES = {"cabinet_2k": 0.045, "cabinet_10k": 0.017, "cabinet_37k": 0.0088, "cabinet_150k": 0.0045}


def mesh_checks(gmsh):
    """Conformity and quality checks from the API (shared nodes, free edges,
    corner angles, Gmsh's own quality measures)."""
    import numpy as np
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    xyz = np.asarray(xyz).reshape(-1, 3)
    uniq = np.unique(np.round(xyz / 1e-9).astype(np.int64), axis=0)
    dup = len(xyz) - len(uniq)
    etypes, etags, enodes = gmsh.model.mesh.getElements(2)
    assert list(etypes) == [3], etypes  # all quads
    q = np.asarray(enodes[0], dtype=np.int64).reshape(-1, 4)
    e = np.sort(np.stack([q, np.roll(q, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    pos = {int(t): i for i, t in enumerate(tags)}
    idx = np.vectorize(pos.get)(q)
    P = xyz[idx]  # (n,4,3)
    a = np.roll(P, 1, axis=1) - P
    b = np.roll(P, -1, axis=1) - P
    cosang = np.einsum("nki,nki->nk", a, b) / (np.linalg.norm(a, axis=2) * np.linalg.norm(b, axis=2))
    ang = np.degrees(np.arccos(np.clip(cosang, -1, 1)))
    el = np.linalg.norm(b, axis=2)
    aspect = el.max(axis=1) / el.min(axis=1)
    # warping: distance of the 4th corner from the plane of the first three, / mean edge
    n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    warp = np.abs(np.einsum("ni,ni->n", P[:, 3] - P[:, 0], n)) / el.mean(axis=1)
    sicn = np.asarray(gmsh.model.mesh.getElementQualities(list(etags[0]), "minSICN"))
    worst = int(np.argmin(ang.min(axis=1)))
    return {
        "all_2d_elements_are_quads": True,
        "duplicate_node_coordinates": int(dup),
        "quad_edges_used_by_1_element": int((counts == 1).sum()),
        "quad_edges_used_by_2_elements": int((counts == 2).sum()),
        "quad_edges_used_by_3plus_elements": int((counts >= 3).sum()),
        "corner_angle_deg_min": float(ang.min()),
        "corner_angle_deg_max": float(ang.max()),
        "worst_corner_angle_element_tag": int(etags[0][worst]),
        "aspect_ratio_max": float(aspect.max()),
        "aspect_ratio_mean": float(aspect.mean()),
        "warping_max": float(warp.max()),
        "gmsh_minSICN_min": float(sicn.min()),
        "gmsh_minSICN_mean": float(sicn.mean()),
    }


def one(name, h):
    """Child process: mesh one size and write its files."""
    import gmsh
    from msh_expected import cross_check, expected_from_model, write_json
    gmsh.initialize(["gmsh", "-setnumber", "h", repr(h)])
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.open(os.path.join(HERE, "cabinet.geo"))
    gmsh.model.mesh.generate(2)
    checks = mesh_checks(gmsh)
    outs = []
    if name == "cabinet_150k":
        outs.append((name + ".msh.gz", 0))
    else:
        outs.append((name + ".msh", 0))
    if name == "cabinet_37k":
        outs.append((name + "_bin.msh", 1))
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    for fname, binary in outs:
        gmsh.option.setNumber("Mesh.Binary", binary)
        path = os.path.join(HERE, fname)
        if fname.endswith(".gz"):
            tmp = path[:-3]
            gmsh.write(tmp)
            with open(tmp, "rb") as f, open(path, "wb") as g:
                g.write(gzip.compress(f.read(), compresslevel=9, mtime=0))
            raw = os.path.getsize(tmp)
            os.remove(tmp)
        else:
            gmsh.write(path)
            raw = os.path.getsize(path)
        exp = expected_from_model(gmsh, fname, 4.1, binary, 0,
                                  note="cabinet.geo with h = %g m" % h)
        exp["mesh_size_h"] = h
        exp["file_size_bytes"] = os.path.getsize(path)
        if fname.endswith(".gz"):
            exp["gzip"] = True
            exp["uncompressed_size_bytes"] = raw
        exp["mesh_checks"] = checks
        cross_check(exp, path)
        base = fname[:-7] if fname.endswith(".msh.gz") else fname[:-4]
        write_json(os.path.join(HERE, base + ".expected.json"), exp)
        print("%-24s %10d B  nodes %7d  elements %7d  %s" % (
            fname, exp["file_size_bytes"], exp["num_nodes"], exp["num_elements"], exp["elements_by_type"]))
        if name == "cabinet_37k" and not binary:
            shutil.copyfile(path, os.path.join(HERE, "cabinet.msh"))
            exp["file"] = "cabinet.msh"
            exp["note"] += "; copy of cabinet_37k.msh (the README default)"
            write_json(os.path.join(HERE, "cabinet.expected.json"), exp)
    print("  checks:", checks)
    gmsh.finalize()


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        one(sys.argv[2], float(sys.argv[3]))
        return
    for name, h in SIZES.items():
        subprocess.run([sys.executable, os.path.abspath(__file__), "--one", name, repr(h)], check=True)


if __name__ == "__main__":
    main()
