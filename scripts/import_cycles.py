#!/usr/bin/env python3
"""List module-level import edges between src files (use crate::..., super::..., crate:: paths in code)
and report cycles (strongly connected components) at file level."""
import os, re, sys
root = sys.argv[1] if len(sys.argv) > 1 else 'src'
files = {}
for dp, _, fs in os.walk(root):
    for f in fs:
        if f.endswith('.rs'):
            p = os.path.join(dp, f)
            rel = os.path.relpath(p, root)[:-3]
            parts = rel.split(os.sep)
            if parts[-1] == 'mod': parts = parts[:-1]
            if parts in (['lib'], ['main']): parts = [] if parts == ['lib'] else ['<main>']
            files[tuple(parts)] = p
mods = set(files)
def resolve(cur, path):
    # cur: module tuple of the file; path: list of segments
    if not path: return None
    if path[0] == 'crate': base, rest = (), path[1:]
    elif path[0] == 'super':
        base = cur
        rest = path
        while rest and rest[0] == 'super':
            base = base[:-1]; rest = rest[1:]
    elif path[0] == 'self': base, rest = cur, path[1:]
    elif path[0] == 'grainspread': base, rest = (), path[1:]
    elif cur + (path[0],) in mods: base, rest = cur, path
    else: return None
    m = base
    best = base
    for seg in rest:
        m = m + (seg,)
        if m in mods: best = m
        else: break
    return best
edge = {}
pat = re.compile(r'\b((?:crate|super|grainspread)(?:::\w+)+)')
def strip_tests(src):
    # drop #[cfg(test)] mod tests { ... } blocks
    i = src.find('#[cfg(test)]')
    return src if i < 0 else src[:i]
for m, p in files.items():
    src = open(p).read()
    src = strip_tests(src)
    src = re.sub(r'//.*', '', src)
    # expand use groups: use crate::a::{b, c::d}
    for um in re.finditer(r'use\s+(\w+::[^;]*);', src, re.S):
        txt = re.sub(r'\s+', '', um.group(1))
        def expand(t):
            if '{' not in t: return [t]
            i = t.index('{'); pre = t[:i]; body = t[i+1:-1]
            out, depth, cur = [], 0, ''
            for ch in body:
                if ch == ',' and depth == 0: out.append(cur); cur = ''; continue
                if ch == '{': depth += 1
                if ch == '}': depth -= 1
                cur += ch
            if cur: out.append(cur)
            res = []
            for o in out:
                for e in expand(o): res.append(pre + e)
            return res
        for t in expand(txt):
            t = t.split(' as ')[0].split('as')[0] if False else t
            segs = [s for s in t.split('::') if s and s != '*']
            segs = [s.split('as')[0] if False else s for s in segs]
            r = resolve(m, segs)
            if r is not None and r != m and not (m[:len(r)] == r and '--strict' not in sys.argv):
                edge.setdefault(m, set()).add(r)
    for pm in pat.finditer(src):
        segs = pm.group(1).split('::')
        r = resolve(m, segs)
        if r is not None and r != m and not (m[:len(r)] == r and '--strict' not in sys.argv):
            edge.setdefault(m, set()).add(r)
# a parent mod.rs declaring children isn't an edge (mod decl); ignore r that's ancestor (handled)
name = lambda m: '/'.join(m) or 'lib'
# Tarjan SCC
idx, low, st, on, sccs, c = {}, {}, [], set(), [], [0]
sys.setrecursionlimit(10000)
def sc(v):
    idx[v] = low[v] = c[0]; c[0] += 1; st.append(v); on.add(v)
    for w in edge.get(v, ()):
        if w not in idx: sc(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], idx[w])
    if low[v] == idx[v]:
        comp = []
        while True:
            w = st.pop(); on.discard(w); comp.append(w)
            if w == v: break
        if len(comp) > 1: sccs.append(comp)
for v in list(files):
    if v not in idx: sc(v)
if '-v' in sys.argv:
    for m in sorted(edge): print(name(m), '->', ', '.join(sorted(name(x) for x in edge[m])))
print(f'{len(files)} files, {sum(len(v) for v in edge.values())} edges, {len(sccs)} cycles')
for comp in sccs:
    cs = set(comp)
    print('CYCLE:', ', '.join(sorted(name(x) for x in comp)))
    for a in sorted(comp):
        for b in sorted(edge.get(a, ())):
            if b in cs: print('   ', name(a), '->', name(b))
