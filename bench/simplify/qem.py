"""QEM baselines at delmesh's vertex counts: pymeshlab quadric edge collapse and
fast-simplification, each writing OFF files for the common measurement."""
import json, os, sys, time
import numpy as np

out = sys.argv[1]
shared = None
for p in [os.path.join(os.path.dirname(__file__), "../../../shared/meshes"), "/work/shared/meshes"]:
    if os.path.isdir(p):
        shared = p
        break
rows = [json.loads(l) for l in open(os.path.join(out, "ours.jsonl")) if l.strip()]

def read_off_like(path):
    # Read through pymeshlab when present (any format), else a minimal OFF/OBJ reader.
    try:
        import pymeshlab
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(path)
        m = ms.current_mesh()
        # Copies: the matrices may view memory the MeshSet frees when it goes away.
        return np.array(m.vertex_matrix(), dtype=np.float64), np.array(m.face_matrix(), dtype=np.int32)
    except ImportError:
        pass
    v, f = [], []
    if path.endswith(".off"):
        toks = open(path).read().split()
        assert toks[0] == "OFF"
        nv, nf = int(toks[1]), int(toks[2])
        i = 4
        for _ in range(nv):
            v.append([float(x) for x in toks[i:i + 3]]); i += 3
        for _ in range(nf):
            k = int(toks[i]); idx = [int(x) for x in toks[i + 1:i + 1 + k]]; i += 1 + k
            for j in range(1, k - 1):
                f.append([idx[0], idx[j], idx[j + 1]])
    else:
        for line in open(path):
            s = line.split()
            if not s: continue
            if s[0] == "v": v.append([float(x) for x in s[1:4]])
            if s[0] == "f":
                idx = [int(x.split("/")[0]) - 1 for x in s[1:]]
                for j in range(1, len(idx) - 1):
                    f.append([idx[0], idx[j], idx[j + 1]])
    return np.array(v, float), np.array(f, np.int64)

def write_off(path, v, f):
    with open(path, "w") as fh:
        fh.write(f"OFF\n{len(v)} {len(f)} 0\n")
        for p in v: fh.write(f"{float(p[0])!r} {float(p[1])!r} {float(p[2])!r}\n")
        for t in f: fh.write(f"3 {t[0]} {t[1]} {t[2]}\n")

timings = []
for r in rows:
    if "error" in r: continue
    name, ratio, target = r["mesh"], r["ratio"], r["target"]
    v, f = read_off_like(os.path.join(shared, name))
    try:
        import fast_simplification as fs
        # fast-simplification targets a face reduction; search it for the vertex count.
        best = None
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            t0 = time.time(); pv, pf = fs.simplify(v.astype(np.float32), f.astype(np.int32), target_reduction=mid); dt = time.time() - t0
            if best is None or abs(len(pv) - target) < abs(len(best[0]) - target):
                best = (pv, pf, dt)
            if len(pv) > target: lo = mid
            elif len(pv) < target: hi = mid
            else: break
        pv, pf, dt = best
        write_off(os.path.join(out, f"{name}.{ratio}.fs.off"), pv, pf)
        timings.append({"mesh": name, "ratio": ratio, "tool": "fast-simplification", "vertices": len(pv), "time_ms": 1e3 * dt})
    except ImportError:
        pass
    try:
        import pymeshlab
        # Every option is given: pymeshlab keeps the values of a filter's last call as the
        # defaults of its next one in the same process (measured: a default run after a quality
        # run gave the quality run's output).
        defaults = dict(qualitythr=0.3, preservenormal=False, qualityweight=False,
                        optimalplacement=True, planarquadric=False)
        # The "mlab_qem_q" anchor: a higher quality threshold, planar quadrics, normals kept.
        quality = dict(defaults, qualitythr=0.5, preservenormal=True, planarquadric=True)
        for suffix, tool, opts in [("pml", "pymeshlab", defaults), ("pmlq", "pymeshlab-quality", quality)]:
            ms = pymeshlab.MeshSet()
            ms.add_mesh(pymeshlab.Mesh(v.copy(), f.copy()))
            # Quadric edge collapse targets faces; 2 * (target - chi) faces gives the target
            # vertex count on a closed mesh (V - E + F = chi with E = 3F/2).
            chi = len(v) - len(f) // 2
            t0 = time.time()
            ms.meshing_decimation_quadric_edge_collapse(targetfacenum=int(2 * (target - chi)),
                                                        preservetopology=True, **opts)
            dt = time.time() - t0
            m = ms.current_mesh()
            write_off(os.path.join(out, f"{name}.{ratio}.{suffix}.off"), m.vertex_matrix(), m.face_matrix())
            timings.append({"mesh": name, "ratio": ratio, "tool": tool, "vertices": m.vertex_number(), "time_ms": 1e3 * dt})
    except ImportError:
        pass
with open(os.path.join(out, "qem_times.jsonl"), "w") as fh:
    for t in timings: fh.write(json.dumps(t) + "\n")
