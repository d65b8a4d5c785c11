#!/usr/bin/env python3
"""The module graph of airgem-runner: which top-level module (folder) uses
which, from the `crate::` paths in its source. Prints the edges, checks
that they have no cycle, and checks the size rules (no file over 600
lines, no function over 120 lines). Exit 1 on a cycle or a rule broken.

    python3 scripts/module_graph.py [--dot]
"""
import os, re, sys

SRC = os.path.join(os.path.dirname(__file__), '..', 'crates', 'runner', 'src')
MAX_FILE, MAX_FN = 600, 120


def top(path):
    rel = os.path.relpath(path, SRC)
    head = rel.split(os.sep)[0]
    return head[:-3] if head.endswith('.rs') else head


def edges():
    out = {}
    for root, _, files in os.walk(SRC):
        for f in files:
            if not f.endswith('.rs'):
                continue
            p = os.path.join(root, f)
            a = top(p)
            if a in ('lib', 'main'):
                continue
            text = open(p, encoding='utf-8').read()
            # Test modules may reach anywhere; they are not part of the graph.
            text = text.split('#[cfg(test)]')[0]
            for b in set(re.findall(r'crate::([a-z_]+)', text)):
                if b != a:
                    out.setdefault(a, set()).add(b)
            if a == 'report':
                for b in set(re.findall(r'super::super::([a-z_]+)', text)):
                    out.setdefault(a, set()).add(b)
    return out


def cycle(g):
    seen, stack = set(), []
    def visit(n):
        if n in stack:
            return stack[stack.index(n):] + [n]
        if n in seen:
            return None
        seen.add(n); stack.append(n)
        for m in sorted(g.get(n, ())):
            c = visit(m)
            if c:
                return c
        stack.pop()
        return None
    for n in sorted(g):
        c = visit(n)
        if c:
            return c
    return None


def sizes():
    bad = []
    fn_start = re.compile(r'^(\s*)(pub(\([a-z]+\))?\s+)?(const\s+)?(unsafe\s+)?fn\s+(\w+)')
    for root, _, files in os.walk(SRC):
        for f in files:
            if not f.endswith('.rs'):
                continue
            p = os.path.join(root, f)
            lines = open(p, encoding='utf-8').read().split('\n')
            rel = os.path.relpath(p, SRC)
            if len(lines) > MAX_FILE:
                bad.append(f'{rel}: {len(lines)} lines (> {MAX_FILE})')
            i = 0
            while i < len(lines):
                m = fn_start.match(lines[i])
                if m and not lines[i].rstrip().endswith(';'):
                    indent = m.group(1)
                    j = i + 1
                    while j < len(lines) and not (lines[j].startswith(indent + '}') and len(lines[j]) - len(lines[j].lstrip()) == len(indent)):
                        j += 1
                    if j - i + 1 > MAX_FN:
                        bad.append(f'{rel}:{i + 1}: fn {m.group(6)} is {j - i + 1} lines (> {MAX_FN})')
                    i = j
                i += 1
    return bad


def main():
    g = edges()
    if '--dot' in sys.argv:
        print('digraph runner {')
        for a in sorted(g):
            for b in sorted(g[a]):
                print(f'  {a} -> {b};')
        print('}')
    else:
        for a in sorted(g):
            print(f'{a} -> {", ".join(sorted(g[a]))}')
    rc = 0
    c = cycle(g)
    if c:
        print('cycle: ' + ' -> '.join(c), file=sys.stderr)
        rc = 1
    for b in sizes():
        print(b, file=sys.stderr)
        rc = 1
    sys.exit(rc)


if __name__ == '__main__':
    main()
