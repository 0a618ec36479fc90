"""The import map of a checkout: each module of samara_nlp (and models/) and the samara_nlp modules it imports
(functions included), one line each. Used to compare layouts before and after a change:

    python tools/import_map.py .            # this checkout
    python tools/import_map.py ../other     # another one
"""
import ast, sys
from pathlib import Path
root = Path(sys.argv[1]); pkg = root / "samara_nlp"
def mods():
    for p in sorted(pkg.rglob("*.py")):
        rel = p.relative_to(pkg).parts
        yield p, ["samara_nlp", *rel[:-1]] + ([] if rel[-1] == "__init__.py" else [rel[-1][:-3]])
    for p in sorted((root / "models").rglob("*.py")):
        rel = p.relative_to(root / "models").parts
        yield p, ["samara_nlp", "models", *rel[:-1]] + ([] if rel[-1] == "__init__.py" else [rel[-1][:-3]])
rows = []
for p, m in mods():
    base = m if p.name == "__init__.py" else m[:-1]
    names = set()
    for node in ast.walk(ast.parse(p.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                head = base[:len(base) - node.level + 1]
                n = ".".join(head + ([node.module] if node.module else []))
            else:
                n = node.module or ""
            if n.startswith("samara_nlp"):
                names.add(n)
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names if a.name.startswith("samara_nlp")}
    short = lambda n: ".".join(n.split(".")[1:3]) or "samara_nlp"
    rows.append((".".join(m[1:]) or "__init__", sorted({short(n) for n in names} - {".".join(m[1:3])})))
for name, deps in rows:
    print(f"{name:40s} -> {', '.join(deps)}")
