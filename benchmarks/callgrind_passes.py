#!/usr/bin/env python3
"""Instructions per particle-step of each pass of the step, from two callgrind runs.

    callgrind_passes.py force_kernel.hpp SHORT.out LONG.out STEPS N

SHORT.out and LONG.out are `valgrind --tool=callgrind --dump-line=yes` runs of shear_throughput
built with -g (same optimisation), differing by STEPS timed steps of N particles; the difference
is split by the source line each instruction comes from: the four force-kernel passes by their
functions in force_kernel.hpp (the law also by lines of contact/*.hpp), the kick-drift and the
end-of-step kick by function name. Prints the top rows and the total.
"""
import re, sys, collections
def parse(path):
    names = {'fl': {}, 'fn': {}}
    cost = collections.Counter()
    fl = fi = fn = None; line = 0; skip = False
    def name(kind, s):
        m = re.match(r'\((\d+)\)(?: (.*))?', s)
        if not m: return s
        if m.group(2): names[kind][m.group(1)] = m.group(2)
        return names[kind][m.group(1)]
    for raw in open(path):
        raw = raw.rstrip('\n')
        if not raw: continue
        if raw.startswith(('fl=', 'fi=', 'fe=')):
            f = name('fl', raw[3:])
            if raw.startswith('fl='): fl = f; fi = f
            else: fi = f
            continue
        if raw.startswith('fn='): fn = name('fn', raw[3:]); fi = fl; continue
        if raw.startswith(('cfn=', 'cfl=', 'cfi=', 'cob=', 'ob=')):
            if raw.startswith(('cfn=')): name('fn', raw[4:])
            if raw.startswith(('cfl=', 'cfi=')): name('fl', raw[4:])
            continue
        if raw.startswith('calls='): skip = True; continue
        if not (raw[0].isdigit() or raw[0] in '+-*'): continue
        parts = raw.split()
        p = parts[0]
        if p.startswith('+'): line += int(p[1:])
        elif p.startswith('-'): line -= int(p[1:])
        elif p == '*': pass
        else: line = int(p)
        if skip: skip = False; continue
        c = int(parts[1]) if len(parts) > 1 else 0
        cost[(fn, fi, line)] += c
    return cost
def bucket(fn, fi, line, ranges):
    if fn and 'kick_drift' in fn: return 'kick-drift'
    if fn and 'end_kick' in fn: return 'end-kick'
    if fn and 'force_kernel' in fn and '::run' in fn:
        if fi.endswith('force_kernel.hpp'):
            for nm, a, b in ranges:
                if a <= line <= b: return nm
            return 'run (loop, finish)'
        if '/contact/' in fi: return 'law'
        if fi.endswith('particle_pass.hpp'): return 'end-kick'
        if fi.endswith('hardware.hpp'): return 'distances'
        if fi.endswith('std_abs.h'): return 'law'
        return 'run: other inlined (' + fi.split('/')[-1] + ')'
    return 'other: ' + (fn or '?')[:60]
def ranges_of(src):
    txt = open(src).read().split('\n')
    marks = {}
    for i, l in enumerate(txt, 1):
        for key, nm in [('static void prefetch_pair', 'distances'), ('static std::size_t distances', 'distances'),
                        ('static void gather', 'gather'), ('static void evaluate', 'law'),
                        ('static void scatter', 'scatter'), ('std::vector<std::vector<batch>> scratch_', 'end')]:
            if key in l and nm not in marks: marks[nm] = i
    order = sorted(marks.items(), key=lambda x: x[1])
    return [(order[k][0], order[k][1] - 2, order[k + 1][1] - 3) for k in range(len(order) - 1)]
if __name__ == '__main__':
    src, a, b, steps, n = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
    rg = ranges_of(src)
    ca, cb = parse(a), parse(b)
    tot = collections.Counter()
    for k, v in cb.items(): tot[bucket(*k, rg)] += v
    for k, v in ca.items(): tot[bucket(*k, rg)] -= v
    allv = sum(tot.values())
    for k, v in sorted(tot.items(), key=lambda x: -x[1])[:14]:
        print(f'{k:40s} {v/steps/n:8.1f} instr/particle-step  {100*v/allv:5.1f}%')
    print(f'{"total":40s} {allv/steps/n:8.1f}')
