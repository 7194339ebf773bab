#!/usr/bin/env python3
"""Keep the docstrings of the stubs (``_diffdrive.pyi``) equal to the runtime ones.

The docstrings of the extension module are written once, as ``///`` doc comments on
the pyo3 items in ``crates/py/src/*.rs`` (pyo3 turns them into ``__doc__``, which is
what ``help()`` shows). IDEs and type checkers read the stubs instead, so the stubs
carry the same text. This tool

- lists every public member of the extension (classes, functions, methods,
  properties, constants) with its runtime docstring and its stub docstring
  (:func:`members`), which ``crates/py/tests/test_docstrings.py`` compares; and
- with ``--write``, copies the runtime docstrings into the stubs in place, so a
  changed doc comment is carried over by running
  ``.venv/bin/python crates/py/tools/stub_docstrings.py --write`` after a build.

Constants (``STATE_SIZE``, ``STANDARD_GRAVITY``, ...) are plain ints and floats at
run time and cannot carry a ``__doc__``; they are documented in the stubs only (an
attribute docstring, which Sphinx and IDEs show) and by their class docstring.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

STUB = Path(__file__).resolve().parents[1] / "python" / "diffdrive" / "_diffdrive.pyi"

# The doc comments of the class constants in crates/py/src/model.rs (not visible at
# run time: the constants are plain ints), for the stubs.
CONSTANT_DOCS = {
    "STATE_SIZE": "Number of states nx: the length of ``state``.",
    "INPUT_SIZE": "Number of inputs nu: the length of ``input``.",
}


@dataclass
class Member:
    """One public member: ``qualname`` is ``Class.member`` or ``function``."""

    qualname: str
    kind: str  # "class", "function", "method", "property", "constant"
    runtime_doc: str | None
    stub_doc: str | None

    @property
    def documented(self) -> bool:
        """Whether it has its docstring where it can: at run time (the source of
        truth), or, for a constant, in the stubs."""
        return bool(self.stub_doc if self.kind == "constant" else self.runtime_doc)


def _clean(doc: str | None) -> str | None:
    if doc is None:
        return None
    doc = inspect.cleandoc(doc)
    return doc or None


def _public(name: str) -> bool:
    return not name.startswith("_")


def _stub_docstring(body: list[ast.stmt], index: int) -> str | None:
    """The docstring right after ``body[index]`` (attribute docstring convention)."""
    if index + 1 < len(body):
        nxt = body[index + 1]
        if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str):
            return _clean(nxt.value.value)
    return None


def _is_property(node: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list)


def stub_tree(path: Path = STUB) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"))


def _exported(tree: ast.Module) -> list[str]:
    names: list[str] = []
    for node in tree.body:
        target = None
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
        elif isinstance(node, ast.AugAssign):
            target, value = node.target, node.value
        if isinstance(target, ast.Name) and target.id == "__all__" and isinstance(value, ast.List):
            names += [elt.value for elt in value.elts if isinstance(elt, ast.Constant)]
    return names


def stub_members(tree: ast.Module) -> dict[str, tuple[str, str | None]]:
    """``qualname -> (kind, stub docstring)`` for every public stub member."""
    exported = set(_exported(tree))
    out: dict[str, tuple[str, str | None]] = {}

    def functions(body: list[ast.stmt], prefix: str, kind: str) -> None:
        for index, node in enumerate(body):
            if isinstance(node, ast.FunctionDef) and _public(node.name):
                key = prefix + node.name
                member_kind = "property" if _is_property(node) else kind
                doc = _clean(ast.get_docstring(node, clean=False))
                previous = out.get(key, (member_kind, None))[1]
                out[key] = (member_kind, doc or previous)
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                name = node.target.id
                if _public(name) and (prefix or name in exported):
                    out[prefix + name] = ("constant", _stub_docstring(body, index))

    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name in exported:
            out[node.name] = ("class", _clean(ast.get_docstring(node, clean=False)))
            functions(node.body, node.name + ".", "method")
    functions([n for n in tree.body if not isinstance(n, ast.ClassDef)], "", "function")
    return {k: v for k, v in out.items() if k.split(".")[0] in exported}


def members(module: ModuleType, tree: ast.Module | None = None) -> list[Member]:
    """Every public member of the stubs, with the runtime docstring beside it."""
    tree = stub_tree() if tree is None else tree
    result = []
    for qualname, (kind, stub_doc) in stub_members(tree).items():
        owner: object = module
        parts = qualname.split(".")
        for part in parts[:-1]:
            owner = getattr(owner, part)
        if kind == "constant":
            runtime = None
        else:
            obj = inspect.getattr_static(owner, parts[-1]) if len(parts) > 1 else getattr(owner, parts[-1])
            obj = getattr(obj, "__func__", obj)
            runtime = _clean(getattr(obj, "__doc__", None))
        result.append(Member(qualname, kind, runtime, stub_doc))
    return result


def _literal(text: str, indent: str) -> list[str]:
    """The lines of a docstring literal for ``text`` at ``indent``."""
    prefix = "r" if "\\" in text else ""
    lines = text.split("\n")
    if len(lines) == 1:
        return [f'{indent}{prefix}"""{text}"""']
    out = [f'{indent}{prefix}"""{lines[0]}']
    out += [f"{indent}{line}" if line else "" for line in lines[1:]]
    out.append(f'{indent}"""')
    return out


def write(module: ModuleType, path: Path = STUB) -> int:
    """Copy the runtime docstrings into the stubs; returns the number changed."""
    source = path.read_text(encoding="utf-8").split("\n")
    tree = ast.parse("\n".join(source))
    docs = {m.qualname: m.runtime_doc for m in members(module, tree) if m.runtime_doc}
    edits: list[tuple[int, int, list[str]]] = []  # (first line, last line (inclusive), new lines), 0-based

    def doc_node(node: ast.FunctionDef | ast.ClassDef) -> ast.Expr | None:
        first = node.body[0]
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
            return first
        return None

    def place(node: ast.FunctionDef | ast.ClassDef, text: str) -> None:
        indent = " " * (node.col_offset + 4)
        existing = doc_node(node)
        if existing is not None:
            if _clean(existing.value.value) == text:  # type: ignore[union-attr]
                return
            edits.append((existing.lineno - 1, existing.end_lineno - 1, _literal(text, indent)))  # type: ignore[operator]
            return
        first = node.body[0]
        if isinstance(node, ast.FunctionDef) and isinstance(first, ast.Expr) and len(node.body) == 1:
            line = source[first.lineno - 1]
            head = line[: first.col_offset].rstrip()
            if first.lineno == node.body[0].end_lineno and line[first.col_offset :].strip() == "...":
                if head.strip():  # `def f(...) -> X: ...` on one line
                    edits.append((first.lineno - 1, first.lineno - 1, [head, *_literal(text, indent)]))
                else:  # `...` on its own line
                    edits.append((first.lineno - 1, first.lineno - 1, _literal(text, indent)))
                return
        # A class without a docstring: insert one before its first statement.
        edits.append((first.lineno - 1, first.lineno - 2, [*_literal(text, indent), ""]))

    def walk(body: list[ast.stmt], prefix: str) -> None:
        last_overload: dict[str, ast.FunctionDef] = {}
        for node in body:
            if isinstance(node, ast.FunctionDef):
                last_overload[node.name] = node
        for index, node in enumerate(body):
            if isinstance(node, ast.ClassDef) and node.name in docs:
                place(node, docs[node.name])
                walk(node.body, node.name + ".")
            elif (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and node.target.id in CONSTANT_DOCS
                and prefix
            ):
                text = CONSTANT_DOCS[node.target.id]
                indent = " " * node.col_offset
                following = _stub_docstring(body, index)
                if following is None:
                    edits.append((node.end_lineno, node.end_lineno - 1, _literal(text, indent)))  # type: ignore[operator]
                elif following != text:
                    nxt = body[index + 1]
                    edits.append((nxt.lineno - 1, nxt.end_lineno - 1, _literal(text, indent)))  # type: ignore[operator]
            elif isinstance(node, ast.FunctionDef) and last_overload.get(node.name) is node:
                text = docs.get(prefix + node.name)
                if text is not None:
                    place(node, text)

    walk(tree.body, "")
    for first, last, lines in sorted(edits, key=lambda e: e[0], reverse=True):
        source[first : last + 1] = lines
    path.write_text("\n".join(source), encoding="utf-8")
    return len(edits)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0] if __doc__ else None)
    parser.add_argument("--write", action="store_true", help="copy the runtime docstrings into the stubs")
    args = parser.parse_args(argv)
    import diffdrive._diffdrive as extension

    if args.write:
        print(f"{write(extension)} docstrings written to {STUB}")
    listed = members(extension)
    missing = [m.qualname for m in listed if not m.documented]
    differ = [m.qualname for m in listed if m.runtime_doc and m.stub_doc != m.runtime_doc]
    print(f"{len(listed)} public members, {len(missing)} without a docstring, {len(differ)} differing")
    for name in missing:
        print(f"  missing: {name}")
    for name in differ:
        print(f"  differs: {name}")
    return 1 if missing or differ else 0


if __name__ == "__main__":
    sys.exit(main())
