#!/usr/bin/env python3
"""One Loop subdivision step of a closed manifold triangle mesh, OFF in, OFF out.

Makes real inputs of a given size for speed measurements (the corpus has no
closed mesh near 50k vertices): corpus/bear.off (13,826 vertices) gives
55,298 (closed, genus 0). Loop's weights (C. Loop, "Smooth subdivision
surfaces based on triangles", M.S. thesis, Utah, 1987): an old vertex of
valence n keeps 1 - n*beta, beta = (5/8 - (3/8 + cos(2pi/n)/4)^2)/n, and takes
beta of each neighbour; an edge point is 3/8, 3/8 of the ends and 1/8, 1/8 of
the opposite vertices.

  tools/loop_subdivide.py corpus/bear.off /tmp/bear_loop.off
"""
import math, sys

def read_off(path):
    toks = []
    with open(path) as f:
        for line in f:
            line = line.split('#')[0]
            toks += line.split()
    assert toks[0].upper().endswith('OFF'); i = 1
    nv, nf = int(toks[i]), int(toks[i+1]); i += 3
    P = [tuple(float(t) for t in toks[i+3*k:i+3*k+3]) for k in range(nv)]; i += 3*nv
    F = []
    for _ in range(nf):
        n = int(toks[i])
        if n != 3: sys.exit("%s: not a triangle mesh" % path)
        F.append(tuple(int(t) for t in toks[i+1:i+4])); i += 4
    return P, F

P, F = read_off(sys.argv[1])
nv = len(P)
edge = {}   # (a,b) sorted -> [opposite vertices]
nbr = [set() for _ in range(nv)]
for a, b, c in F:
    for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
        edge.setdefault((min(u, v), max(u, v)), []).append(w)
        nbr[u].add(v); nbr[v].add(u)
if not all(len(o) == 2 for o in edge.values()):
    sys.exit("%s: not a closed manifold triangle mesh (an edge without exactly two faces)" % sys.argv[1])
eid = {}
out = []
for v in range(nv):
    n = len(nbr[v])
    beta = (5/8 - (3/8 + math.cos(2*math.pi/n)/4)**2) / n
    s = [sum(P[u][k] for u in nbr[v]) for k in range(3)]
    out.append(tuple((1 - n*beta)*P[v][k] + beta*s[k] for k in range(3)))
for (a, b), (c, d) in sorted(edge.items()):
    eid[(a, b)] = len(out)
    out.append(tuple(3/8*(P[a][k]+P[b][k]) + 1/8*(P[c][k]+P[d][k]) for k in range(3)))
def e(u, v): return eid[(min(u, v), max(u, v))]
NF = []
for a, b, c in F:
    ab, bc, ca = e(a, b), e(b, c), e(c, a)
    NF += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
with open(sys.argv[2], 'w') as f:
    f.write("OFF\n%d %d 0\n" % (len(out), len(NF)))
    for p in out: f.write("%.17g %.17g %.17g\n" % p)
    for t in NF: f.write("3 %d %d %d\n" % t)
