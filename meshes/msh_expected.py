"""Shared helpers for drumvib's mesh generators (meshes/make_meshes.py and
fem/tests/data/msh/make_fixtures.py).

* `expected_from_model(...)` computes the `<name>.expected.json` content from
  the *gmsh API* (the in-memory model after meshing), applying the rules Gmsh
  follows when it writes a file (which entities are saved, and the MSH 2.2
  per-physical-tag element duplication).
* `parse_msh(path)` is a small independent reader (MSH 2.2 / 4.1, ASCII and
  binary, optional .gz) used only to *cross-check* that the API-derived
  expectations match what Gmsh actually wrote.  It is not the source of the
  expected values.

Area convention: triangle = 0.5*|(p1-p0)x(p2-p0)|, quadrangle =
0.5*|(p2-p0)x(p3-p1)| (vector area; exact for planar quads), using only the
corner nodes of higher-order elements.
"""
import gzip
import json
import math
import struct

import numpy as np

# element type -> (number of nodes, dimension, corner nodes)
ELEM_INFO = {
    1: (2, 1, 2), 2: (3, 2, 3), 3: (4, 2, 4), 4: (4, 3, 4), 5: (8, 3, 8),
    6: (6, 3, 6), 7: (5, 3, 5), 8: (3, 1, 2), 9: (6, 2, 3), 10: (9, 2, 4),
    11: (10, 3, 4), 12: (27, 3, 8), 13: (18, 3, 6), 14: (14, 3, 5),
    15: (1, 0, 1), 16: (8, 2, 4), 17: (20, 3, 8), 18: (15, 3, 6),
    19: (13, 3, 5), 20: (9, 2, 3), 21: (10, 2, 3), 26: (4, 1, 2),
    27: (5, 1, 2), 28: (6, 1, 2), 29: (20, 3, 4), 30: (35, 3, 4),
    31: (56, 3, 4), 92: (64, 3, 8), 93: (125, 3, 8),
}
# 2D element types whose corners form a triangle / quadrangle
TRI_TYPES = {2, 9, 20, 21, 22, 23, 24, 25}
QUAD_TYPES = {3, 10, 16, 36, 37, 38, 47, 48}


def elem_area(pts):
    """pts: (k,3) corner coordinates (k = 3 or 4)."""
    if len(pts) == 3:
        return 0.5 * float(np.linalg.norm(np.cross(pts[1] - pts[0], pts[2] - pts[0])))
    return 0.5 * float(np.linalg.norm(np.cross(pts[2] - pts[0], pts[3] - pts[1])))


def corner_angles(pts):
    k = len(pts)
    out = []
    for i in range(k):
        a = pts[(i - 1) % k] - pts[i]
        b = pts[(i + 1) % k] - pts[i]
        c = np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))
        out.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    return out


def _ncorner(etype):
    if etype in TRI_TYPES:
        return 3
    if etype in QUAD_TYPES:
        return 4
    return None


def _summary_2d(elem_list, coord):
    """elem_list: iterable of (etype, node tag list). coord: tag -> np.array."""
    area = 0.0
    amin, amax = 180.0, 0.0
    n2d = 0
    for etype, nodes in elem_list:
        k = _ncorner(etype)
        if k is None:
            continue
        n2d += 1
        pts = np.array([coord[t] for t in nodes[:k]])
        area += elem_area(pts)
        ang = corner_angles(pts)
        amin = min(amin, min(ang))
        amax = max(amax, max(ang))
    return area, amin, amax, n2d


def expected_from_model(gmsh, name, version, binary, save_all, note=""):
    """Summarise what Gmsh writes for the current model with these options."""
    model = gmsh.model
    phys = model.getPhysicalGroups()
    # physical tags per entity
    ent_phys = {}
    for dim, ptag in phys:
        for e in model.getEntitiesForPhysicalGroup(dim, ptag):
            ent_phys.setdefault((dim, int(e)), []).append(ptag)
    if save_all or not phys:
        saved = [(d, t) for d, t in model.getEntities()]
    else:
        saved = sorted(ent_phys)
    by_type = {}
    nelem_file = 0
    node_set = set()
    elems2d = []
    etags = []
    for dim, tag in saved:
        types, tags, nodes = model.mesh.getElements(dim, tag)
        mult = 1
        if version < 3 and not save_all and phys:
            # MSH 2.2 stores one physical tag per element line: Gmsh writes
            # the element once per physical group of its entity.
            mult = len(ent_phys.get((dim, tag), [])) or 1
        for et, tg, nd in zip(types, tags, nodes):
            et = int(et)
            nn = ELEM_INFO[et][0] if et in ELEM_INFO else len(nd) // max(1, len(tg))
            by_type[et] = by_type.get(et, 0) + len(tg) * mult
            nelem_file += len(tg) * mult
            etags.extend(int(x) for x in tg)
            arr = np.asarray(nd, dtype=np.int64).reshape(-1, nn)
            node_set.update(int(x) for x in np.unique(arr))
            if dim == 2:
                elems2d.extend((et, list(r)) for r in arr.tolist())
        ntags, _, _ = model.mesh.getNodes(dim, tag, includeBoundary=True)
        node_set.update(int(x) for x in ntags)
    all_tags, all_xyz, _ = model.mesh.getNodes()
    coord = {int(t): np.array(all_xyz[3 * i:3 * i + 3]) for i, t in enumerate(all_tags)}
    xyz = np.array([coord[t] for t in sorted(node_set)])
    area, amin, amax, n2d = _summary_2d(elems2d, coord)
    groups = []
    point_groups = {}
    point_nodes = {}
    for dim, ptag in phys:
        gname = model.getPhysicalName(dim, ptag)
        ne = 0
        for e in model.getEntitiesForPhysicalGroup(dim, ptag):
            _, tags, _ = model.mesh.getElements(dim, int(e))
            ne += sum(len(t) for t in tags)
        gnodes, gxyz = model.mesh.getNodesForPhysicalGroup(dim, ptag)
        groups.append({"dim": dim, "tag": ptag, "name": gname,
                       "num_elements": ne, "num_nodes": len(gnodes)})
        if dim == 0:
            point_nodes[gname] = [{"node_tag": int(t), "xyz": [float(v) for v in gxyz[3 * i:3 * i + 3]]}
                                  for i, t in enumerate(gnodes)]
        if dim == 0 and len(gnodes) == 1:
            point_groups[gname] = {"node_tag": int(gnodes[0]),
                                   "xyz": [float(v) for v in gxyz[:3]]}
    lost = version < 3 and save_all and phys
    if lost:
        # Gmsh 4.15 writes MSH 2.2 with SaveAll=1 with physical tag 0 on
        # EVERY element (even those of physical entities): the file keeps the
        # $PhysicalNames but no element refers to them.  Its node numbers are
        # also re-indexed in entity order, so API node tags are not file tags.
        for g in groups:
            g["num_elements_in_model"] = g["num_elements"]
            g["num_nodes_in_model"] = g["num_nodes"]
            g["num_elements"] = 0
            g["num_nodes"] = 0
        point_groups_model = point_groups
        point_groups = {}
        point_nodes = {}
    multi = [{"dim": d, "entity": t, "physical_tags": p}
             for (d, t), p in sorted(ent_phys.items()) if len(p) > 1]
    nt = sorted(node_set)
    out = {
        "file": name,
        "generator": "gmsh " + gmsh.__version__ + " (python API)",
        "msh_version": "2.2" if version < 3 else "4.1",
        "binary": bool(binary),
        "save_all": bool(save_all),
        "note": note,
        "num_nodes": len(node_set),
        "node_tag_min": nt[0],
        "node_tag_max": nt[-1],
        "num_elements": nelem_file,
        "element_tag_min": min(etags),
        "element_tag_max": max(etags),
        "elements_by_type": {str(k): by_type[k] for k in sorted(by_type)},
        "physical_groups": groups,
        "entities_with_several_physical_tags": multi,
        "bounding_box": {"min": [float(v) for v in xyz.min(axis=0)],
                         "max": [float(v) for v in xyz.max(axis=0)]},
        "num_2d_elements": n2d,
        "total_area": area,
        "area_formula": "tri 0.5|(p1-p0)x(p2-p0)|, quad 0.5|(p2-p0)x(p3-p1)|, corner nodes only",
        "corner_angle_deg": {"min": amin, "max": amax},
        "point_groups": point_groups,
        "point_group_nodes": point_nodes,
    }
    if lost:
        out["physical_tags_lost_in_file"] = True
        out["point_groups_in_model_only"] = point_groups_model
    return out


# --------------------------------------------------------------------------
# independent cross-check reader (verification only)
# --------------------------------------------------------------------------

def _open(path):
    with open(path, "rb") as f:
        data = f.read()
    if path.endswith(".gz"):
        data = gzip.decompress(data)
    return data


class _Buf:
    def __init__(self, data):
        self.d = data
        self.p = 0

    def line(self):
        e = self.d.index(b"\n", self.p)
        s = self.d[self.p:e]
        self.p = e + 1
        return s.decode().strip()

    def take(self, fmt):
        v = struct.unpack_from("<" + fmt, self.d, self.p)
        self.p += struct.calcsize("<" + fmt)
        return v

    def arr(self, dtype, n):
        a = np.frombuffer(self.d, dtype=dtype, count=n, offset=self.p)
        self.p += a.nbytes
        return a


def parse_msh(path):
    """Return dict(version, binary, names{(dim,tag):name}, nodes{tag:xyz},
    elements[(etype, tag, nodes, ent_dim, ent_tag, phys_tags)],
    entity_phys{(dim,tag):[ptags]})."""
    b = _Buf(_open(path))
    res = {"names": {}, "nodes": {}, "elements": [], "entity_phys": {}, "sections": []}
    binary = False
    while b.p < len(b.d):
        ln = b.line()
        if not ln:
            continue
        res["sections"].append(ln)
        if ln == "$MeshFormat":
            v, ft, ds = b.line().split()
            res["version"] = v
            binary = ft == "1"
            res["binary"] = binary
            if binary:
                (one,) = b.take("i")
                assert one == 1
                b.line()
            assert b.line() == "$EndMeshFormat"
        elif ln == "$PhysicalNames":
            n = int(b.line())
            for _ in range(n):
                s = b.line()
                d, t, nm = s.split(None, 2)
                res["names"][(int(d), int(t))] = nm.strip('"')
            assert b.line() == "$EndPhysicalNames"
        elif ln == "$Entities":
            _entities(b, binary, res)
        elif ln == "$Nodes":
            if res["version"].startswith("4"):
                _nodes41(b, binary, res)
            else:
                _nodes22(b, binary, res)
        elif ln == "$Elements":
            if res["version"].startswith("4"):
                _elems41(b, binary, res)
            else:
                _elems22(b, binary, res)
        elif ln.startswith("$"):
            end = "$End" + ln[1:]
            while b.line() != end:
                pass
    return res


def _ascii_until(b, end):
    lines = []
    while True:
        ln = b.line()
        if ln == end:
            return " ".join(lines).split()
        lines.append(ln)


def _entities(b, binary, res):
    if binary:
        counts = b.take("4Q")
        for dim, n in enumerate(counts):
            for _ in range(n):
                (tag,) = b.take("i")
                b.take("3d" if dim == 0 else "6d")
                (nph,) = b.take("Q")
                ph = list(b.take("%di" % nph)) if nph else []
                res["entity_phys"][(dim, tag)] = ph
                if dim > 0:
                    (nb,) = b.take("Q")
                    b.take("%di" % nb)
        b.line()
        assert b.line() == "$EndEntities"
    else:
        t = iter(_ascii_until(b, "$EndEntities"))
        counts = [int(next(t)) for _ in range(4)]
        for dim, n in enumerate(counts):
            for _ in range(n):
                tag = int(next(t))
                for _ in range(3 if dim == 0 else 6):
                    float(next(t))
                nph = int(next(t))
                ph = [int(next(t)) for _ in range(nph)]
                res["entity_phys"][(dim, tag)] = ph
                if dim > 0:
                    nb = int(next(t))
                    for _ in range(nb):
                        next(t)


def _nodes41(b, binary, res):
    nodes = res["nodes"]
    res["node_blocks"] = []
    if binary:
        nblk, nn, mn, mx = b.take("4Q")
        for _ in range(nblk):
            ed, et, par, n = b.take("iiiQ")
            tags = b.arr("<u8", n)
            xyz = b.arr("<f8", n * (3 + (ed if par else 0))).reshape(n, -1)
            res["node_blocks"].append((ed, et, n))
            for t, x in zip(tags.tolist(), xyz[:, :3]):
                nodes[t] = np.array(x)
        b.line()
        assert b.line() == "$EndNodes"
    else:
        t = iter(_ascii_until(b, "$EndNodes"))
        nblk, nn, mn, mx = (int(next(t)) for _ in range(4))
        for _ in range(nblk):
            ed, et, par, n = (int(next(t)) for _ in range(4))
            tags = [int(next(t)) for _ in range(n)]
            res["node_blocks"].append((ed, et, n))
            for tg in tags:
                x = np.array([float(next(t)) for _ in range(3)])
                if par:
                    for _ in range(ed):
                        next(t)
                nodes[tg] = x
    assert len(nodes) == nn, (len(nodes), nn)
    res["node_header"] = (nblk, nn, mn, mx)


def _nodes22(b, binary, res):
    n = int(b.line())
    if binary:
        rec = np.frombuffer(b.d, dtype=np.dtype([("t", "<i4"), ("x", "<f8", 3)]), count=n, offset=b.p)
        b.p += rec.nbytes
        for t, x in zip(rec["t"].tolist(), rec["x"]):
            res["nodes"][t] = np.array(x)
        b.line()
        assert b.line() == "$EndNodes"
    else:
        t = iter(_ascii_until(b, "$EndNodes"))
        for _ in range(n):
            tg = int(next(t))
            res["nodes"][tg] = np.array([float(next(t)) for _ in range(3)])
    assert len(res["nodes"]) == n


def _elems41(b, binary, res):
    el = res["elements"]
    if binary:
        nblk, ne, mn, mx = b.take("4Q")
        for _ in range(nblk):
            ed, et, ty, n = b.take("iiiQ")
            nn = ELEM_INFO[ty][0]
            a = b.arr("<u8", n * (nn + 1)).reshape(n, nn + 1)
            ph = res["entity_phys"].get((ed, et), [])
            for r in a.tolist():
                el.append((ty, r[0], r[1:], ed, et, ph))
        b.line()
        assert b.line() == "$EndElements"
    else:
        t = iter(_ascii_until(b, "$EndElements"))
        nblk, ne, mn, mx = (int(next(t)) for _ in range(4))
        for _ in range(nblk):
            ed, et, ty, n = (int(next(t)) for _ in range(4))
            nn = ELEM_INFO[ty][0]
            ph = res["entity_phys"].get((ed, et), [])
            for _ in range(n):
                r = [int(next(t)) for _ in range(nn + 1)]
                el.append((ty, r[0], r[1:], ed, et, ph))
    assert len(el) == ne, (len(el), ne)


def _elems22(b, binary, res):
    n = int(b.line())
    el = res["elements"]
    if binary:
        while len(el) < n:
            ty, cnt, ntag = b.take("3i")
            nn = ELEM_INFO[ty][0]
            a = b.arr("<i4", cnt * (1 + ntag + nn)).reshape(cnt, -1)
            for r in a.tolist():
                tags = r[1:1 + ntag]
                el.append((ty, r[0], r[1 + ntag:], ELEM_INFO[ty][1], tags[1] if ntag > 1 else 0,
                           [tags[0]] if ntag and tags[0] else []))
        b.line()
        assert b.line() == "$EndElements"
    else:
        t = iter(_ascii_until(b, "$EndElements"))
        for _ in range(n):
            tg, ty, ntag = int(next(t)), int(next(t)), int(next(t))
            tags = [int(next(t)) for _ in range(ntag)]
            nodes = [int(next(t)) for _ in range(ELEM_INFO[ty][0])]
            el.append((ty, tg, nodes, ELEM_INFO[ty][1], tags[1] if ntag > 1 else 0,
                       [tags[0]] if ntag and tags[0] else []))
    assert len(el) == n


def summary_from_parse(p):
    """Same key quantities as expected_from_model, from the parsed file."""
    by_type = {}
    for e in p["elements"]:
        by_type[e[0]] = by_type.get(e[0], 0) + 1
    xyz = np.array(list(p["nodes"].values()))
    # unique elements for area (2.2 may duplicate an element per physical tag)
    seen = {}
    for e in p["elements"]:
        seen[(e[0], tuple(e[2]))] = e
    area, amin, amax, n2d = _summary_2d(((e[0], e[2]) for e in seen.values()), p["nodes"])
    groups = {}
    for (dim, tag), nm in p["names"].items():
        groups[(dim, tag)] = {"name": nm, "elems": set(), "nodes": set()}
    for e in p["elements"]:
        dim = ELEM_INFO[e[0]][1]
        for ph in e[5]:
            g = groups.setdefault((dim, ph), {"name": "", "elems": set(), "nodes": set()})
            g["elems"].add((e[0], tuple(e[2])))
            g["nodes"].update(e[2])
    return {
        "num_nodes": len(p["nodes"]),
        "num_elements": len(p["elements"]),
        "elements_by_type": {str(k): by_type[k] for k in sorted(by_type)},
        "bounding_box": {"min": xyz.min(axis=0).tolist(), "max": xyz.max(axis=0).tolist()},
        "total_area": area,
        "groups": {(d, t): (g["name"], len(g["elems"]), len(g["nodes"])) for (d, t), g in groups.items()},
        "node_tag_min": min(p["nodes"]), "node_tag_max": max(p["nodes"]),
    }


def cross_check(exp, path):
    """Raise AssertionError if the file disagrees with the API expectations."""
    p = parse_msh(path)
    s = summary_from_parse(p)
    for k in ("num_nodes", "num_elements", "elements_by_type", "node_tag_min", "node_tag_max"):
        assert s[k] == exp[k], (path, k, s[k], exp[k])
    for a, c in zip(s["bounding_box"]["min"] + s["bounding_box"]["max"],
                    exp["bounding_box"]["min"] + exp["bounding_box"]["max"]):
        assert abs(a - c) < 1e-12, (path, "bbox")
    assert abs(s["total_area"] - exp["total_area"]) <= 1e-9 * max(1.0, exp["total_area"]), (path, "area")
    for g in exp["physical_groups"]:
        got = s["groups"].get((g["dim"], g["tag"]))
        assert got is not None, (path, g)
        assert got[0] == g["name"], (path, g, got)
        if exp.get("physical_tags_lost_in_file"):
            assert got[1] == 0 and got[2] == 0, (path, g, got)
            continue
        assert got[1] == g["num_elements"], (path, g, got)
        assert got[2] == g["num_nodes"], (path, g, got)
    for nm, pg in exp["point_groups"].items():
        x = p["nodes"][pg["node_tag"]]
        assert np.allclose(x, np.array(pg["xyz"]), rtol=1e-15, atol=1e-15), (path, nm)
    return p


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
