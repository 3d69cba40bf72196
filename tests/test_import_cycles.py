"""No import cycles among the modules of softenvs/, agents/ (softenvs.agents) and hw_bridge/
(softenvs.hw), as a code map draws them: every ``import``/``from ... import`` anywhere in a module
(module level, inside functions or classes, under ``TYPE_CHECKING``) is an edge to the module it
names (``from pkg import sub`` to ``pkg.sub`` when ``sub`` is a module, else to ``pkg``)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"softenvs": "softenvs", "agents": "softenvs.agents", "hw_bridge": "softenvs.hw"}


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Module name -> file for every .py under the three folders."""
    out = {}
    for folder, prefix in FOLDERS.items():
        for path in sorted((root / folder).rglob("*.py")):
            rel = path.relative_to(root / folder).with_suffix("")
            parts = [p for p in rel.parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([prefix, *parts])] = path
    return out


def _resolve(name: str, mods: dict[str, Path]) -> str | None:
    """The longest prefix of ``name`` that is one of our modules (None: not ours)."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        cand = ".".join(parts[:k])
        if cand in mods:
            return cand
    return None


def imports_of(name: str, path: Path, mods: dict[str, Path]) -> set[str]:
    """Our modules that module ``name`` (file ``path``) imports anywhere in its body."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
        else:
            continue
        for t in targets:
            hit = _resolve(t, mods)
            if hit is not None and hit != name:
                out.add(hit)
    return out


def graph(root: Path = ROOT) -> dict[str, set[str]]:
    mods = modules(root)
    return {name: imports_of(name, path, mods) for name, path in mods.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]
    for start in sorted(g):
        if start in index:
            continue
        work = [(start, iter(sorted(g[start])))]
        index[start] = low[start] = counter[0]
        counter[0] += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(g.get(w, ())))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def a_cycle(g: dict[str, set[str]], comp: list[str]) -> list[str]:
    """One closed path through a component (shortest from its first module back to itself)."""
    members, start = set(comp), comp[0]
    prev, frontier = {start: None}, [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(g[v] & members):
                if w == start:
                    path = [v]
                    while prev[path[-1]] is not None:
                        path.append(prev[path[-1]])
                    return [*reversed(path), start]
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return comp


def test_the_checker_finds_a_cycle(tmp_path):
    pkg = tmp_path / "softenvs"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..a import x\n")
    (pkg / "c.py").write_text("import softenvs.a\n")
    (tmp_path / "agents").mkdir()
    (tmp_path / "agents" / "d.py").write_text("from softenvs.hw.e import y\n")
    (tmp_path / "hw_bridge").mkdir()
    (tmp_path / "hw_bridge" / "e.py").write_text("from softenvs.agents import d\n")
    g = graph(tmp_path)
    assert g["softenvs.c"] == {"softenvs.a"}
    assert sorted(map(sorted, cycles(g))) == [["softenvs.a", "softenvs.sub.b"],
                                              ["softenvs.agents.d", "softenvs.hw.e"]]


def test_no_import_cycles():
    g = graph()
    assert len(g) > 100  # the three folders were found
    found = cycles(g)
    msg = "\n".join(" -> ".join(a_cycle(g, c)) + f"   ({len(c)} modules: {', '.join(c)})" for c in found)
    assert not found, f"import cycles:\n{msg}"
