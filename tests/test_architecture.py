"""The layers of DEVELOPERS.md hold in the code: no module of quanta_jax imports a module of
a higher layer, and no import cycle exists, counting imports inside functions too (a cycle
hidden in a function still ties the modules together)."""
import ast
from pathlib import Path

ROOT = Path(__file__).parents[1] / "quanta_jax"
# top to bottom; a module belongs to the first layer whose prefix it has
LAYERS = [
    ("face", ("quanta_jax", "quanta_jax.cli", "quanta_jax.plotting")),
    ("lab", ("quanta_jax.validation", "quanta_jax.lab")),
    ("driver", ("quanta_jax.driver", "quanta_jax.io")),
    ("scenes", ("quanta_jax.scenes",)),
    ("composition", ("quanta_jax.compose",)),
    ("physics", ("quanta_jax.physics",)),
    ("ground", ("quanta_jax.core", "quanta_jax._version")),
]


def _modules() -> dict:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(modules) -> dict:
    """module -> the quanta_jax modules it imports (``from a.b import c`` counts a.b.c where
    c is a module, else a.b)."""
    graph = {m: set() for m in modules}
    for m, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("quanta_jax"):
                subs = {f"{node.module}.{a.name}" for a in node.names} & modules.keys()
                graph[m] |= subs or ({node.module} & modules.keys())
            elif isinstance(node, ast.Import):
                graph[m] |= {a.name for a in node.names} & modules.keys()
    return graph


def _layer(module: str) -> int:
    best = None
    for k, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and (best is None
                                                                or len(p) > best[1]):
                best = (k, len(p))
    return best[0]


def test_imports_point_down_the_layers():
    graph = _imports(_modules())
    upward = sorted(f"{a} ({LAYERS[_layer(a)][0]}) imports {b} ({LAYERS[_layer(b)][0]})"
                    for a, targets in graph.items() for b in targets
                    if _layer(b) < _layer(a))
    assert not upward, "\n".join(upward)


def test_no_import_cycles():
    graph = _imports(_modules())
    # Tarjan's strongly connected components, iteratively
    index, low, on, stack, cycles, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        work = [(v, iter(sorted(graph[v])))]
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    if len(comp) > 1:
                        cycles.append(sorted(comp))
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on:
                low[node] = min(low[node], index[child])

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, cycles
