"""Docstring completeness of the public API (issue 3: "a test fails on an undocumented parameter").

Two families of checks:

* Python-defined objects in ``arso.__all__`` -- functions, classes (their constructor,
  dataclass or not) and the classes' public methods and properties: the numpydoc docstring
  parses without warnings, has a summary line, and its ``Parameters`` section names every
  parameter of the signature (``self``/``cls`` excepted; ``*args``/``**kwargs`` by their
  starred names), each with a description, and no parameter the signature does not have;
  a function or method annotated to return something has a ``Returns`` section. Dataclass
  fields count as constructor parameters: an ``Attributes`` section does not stand in for
  ``Parameters``.
* The compiled ``arso._core`` extension, whose documentation is the stub
  ``python/arso/_core.pyi``: the stub declares every class and function the extension
  exports, and every ``__new__`` (and method) parameter list in the stub equals the one the
  extension reports through ``__text_signature__`` -- names, order, kinds and defaults.

Each object is its own test case (ids like ``arso.models.MassSpringChain.full_model``), so a
failure names the object and the parameter.
"""

from __future__ import annotations

import ast
import inspect
import warnings
from pathlib import Path
from typing import Any

import pytest
from numpydoc.docscrape import NumpyDocString

import arso
import arso._core as core

PYI = Path(arso.__file__).with_name("_core.pyi")


# ---------------------------------------------------------------------------------------
# Collection of the Python-defined public callables


def _is_python_defined(obj: Any) -> bool:
    module = getattr(obj, "__module__", "") or ""
    return module.startswith("arso.") and module != "arso._core"


def _is_protocol(cls: type) -> bool:
    return bool(getattr(cls, "_is_protocol", False))


def _own_public_members(cls: type) -> list[tuple[str, Any]]:
    """Public methods and properties defined by ``cls`` or its arso base classes."""
    seen: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        if not _is_python_defined(klass):
            continue
        for name, value in vars(klass).items():
            if name.startswith("_"):
                continue
            if isinstance(value, (staticmethod, classmethod)):
                seen[name] = value.__func__
            elif isinstance(value, property) or inspect.isfunction(value):
                seen[name] = value
    return sorted(seen.items())


def _collect() -> list[tuple[str, str, Any]]:
    """(id, kind, object) for every Python-defined public callable; kind in function/class/method/property."""
    out: list[tuple[str, str, Any]] = []
    for name in arso.__all__:
        obj = getattr(arso, name)
        if not _is_python_defined(obj):
            continue
        qual = f"{obj.__module__}.{obj.__qualname__}"
        if inspect.isfunction(obj):
            out.append((qual, "function", obj))
        elif inspect.isclass(obj):
            out.append((qual, "class", obj))
            for mname, member in _own_public_members(obj):
                kind = "property" if isinstance(member, property) else "method"
                out.append((f"{qual}.{mname}", kind, member))
    return out


ITEMS = _collect()


def _parse(doc: str | None, where: str) -> NumpyDocString:
    assert doc, f"{where}: no docstring"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an unknown or malformed section is a documentation bug
        try:
            return NumpyDocString(inspect.cleandoc(doc))
        except Exception as exc:  # noqa: BLE001 -- report any parse failure as a test failure
            pytest.fail(f"{where}: numpydoc cannot parse the docstring: {exc}")


def _documented(parsed: NumpyDocString) -> dict[str, str]:
    """Documented parameter names (``a, b : ...`` split) to their description."""
    names: dict[str, str] = {}
    for param in parsed["Parameters"]:
        desc = "\n".join(param.desc).strip()
        for part in param.name.split(","):
            part = part.strip()
            if part:
                names[part] = desc
    return names


def _signature_names(sig: inspect.Signature) -> list[str]:
    names = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            names.append(f"*{p.name}")
        elif p.kind is inspect.Parameter.VAR_KEYWORD:
            names.append(f"**{p.name}")
        else:
            names.append(p.name)
    return names


def _target(kind: str, obj: Any) -> tuple[str | None, inspect.Signature | None]:
    """Docstring that must document the parameters, and the signature (None: no parameters)."""
    if kind == "property":
        return obj.fget.__doc__, None
    if kind == "class":
        if _is_protocol(obj):
            return obj.__doc__, None  # a protocol has no constructor to document
        if issubclass(obj, BaseException) and "__init__" not in vars(obj) and "__new__" not in vars(obj):
            return obj.__doc__, None  # an exception or warning class with the builtin constructor
        init = vars(obj).get("__init__")
        doc = obj.__doc__
        if init is not None and init.__doc__ and "Parameters" in init.__doc__ and "Parameters" not in (doc or ""):
            doc = init.__doc__  # numpydoc allows the constructor's own docstring
        return doc, inspect.signature(obj)
    return obj.__doc__, inspect.signature(obj)


def test_collection_is_not_empty() -> None:
    kinds = {kind for _, kind, _ in ITEMS}
    assert {"function", "class", "method", "property"} <= kinds
    assert len(ITEMS) > 100  # the public API has ~60 Python-defined names and their members


@pytest.mark.parametrize("kind,obj", [(k, o) for _, k, o in ITEMS], ids=[i for i, _, _ in ITEMS])
def test_docstring_summary_and_parameters(kind: str, obj: Any) -> None:
    where = f"{kind} {getattr(obj, '__qualname__', obj)}"
    doc, sig = _target(kind, obj)
    parsed = _parse(doc, where)
    summary = " ".join(parsed["Summary"]).strip()
    assert summary, f"{where}: no summary line"
    documented = _documented(parsed)
    if sig is None:
        return
    wanted = _signature_names(sig)
    missing = [p for p in wanted if p not in documented]
    assert not missing, f"{where}: parameters missing from the Parameters section: {missing}"
    empty = [p for p in wanted if not documented[p]]
    assert not empty, f"{where}: parameters documented without a description: {empty}"
    extra = [p for p in documented if p not in wanted]
    assert not extra, f"{where}: Parameters section names parameters the signature does not have: {extra}"
    if kind in ("function", "method") and sig.return_annotation not in (None, "None", inspect.Signature.empty):
        assert parsed["Returns"] or parsed["Yields"], f"{where}: returns {sig.return_annotation} but has no Returns section"


def test_undocumented_parameter_is_caught() -> None:
    """The check itself fails on a missing parameter (guards against a vacuous test)."""

    def f(a: int, b: int) -> int:
        """Add.

        Parameters
        ----------
        a : int
            First.
        """
        return a + b

    with pytest.raises(AssertionError, match=r"missing from the Parameters section: \['b'\]"):
        test_docstring_summary_and_parameters("function", f)

    def g(a: int) -> int:
        """
        Parameters
        ----------
        a : int
            First.
        """
        return a

    with pytest.raises(AssertionError, match="no summary line"):
        test_docstring_summary_and_parameters("function", g)


# ---------------------------------------------------------------------------------------
# The compiled extension against its stub


def _stub() -> ast.Module:
    return ast.parse(PYI.read_text(encoding="utf-8"))


def _stub_defs() -> tuple[dict[str, ast.ClassDef], dict[str, ast.FunctionDef], set[str]]:
    classes: dict[str, ast.ClassDef] = {}
    funcs: dict[str, ast.FunctionDef] = {}
    names: set[str] = set()
    for node in _stub().body:
        if isinstance(node, ast.ClassDef):
            classes[node.name] = node
            names.add(node.name)
        elif isinstance(node, ast.FunctionDef):
            funcs[node.name] = node
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return classes, funcs, names


def _core_exports() -> list[str]:
    return sorted(n for n in dir(core) if not n.startswith("_"))


def _stub_params(fn: ast.FunctionDef) -> list[tuple[str, str, Any]]:
    """(name, kind, default) of a stub function, ``self`` dropped; default ``inspect._empty`` if none."""
    a = fn.args
    out: list[tuple[str, str, Any]] = []
    positional = [*a.posonlyargs, *a.args]
    defaults = [inspect.Parameter.empty] * (len(positional) - len(a.defaults)) + [ast.literal_eval(d) for d in a.defaults]
    for i, (arg, default) in enumerate(zip(positional, defaults)):
        kind = "POSITIONAL_ONLY" if i < len(a.posonlyargs) else "POSITIONAL_OR_KEYWORD"
        out.append((arg.arg, kind, default))
    if a.vararg is not None:
        out.append((a.vararg.arg, "VAR_POSITIONAL", inspect.Parameter.empty))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "KEYWORD_ONLY", inspect.Parameter.empty if d is None else ast.literal_eval(d)))
    if a.kwarg is not None:
        out.append((a.kwarg.arg, "VAR_KEYWORD", inspect.Parameter.empty))
    if out and out[0][0] in ("self", "cls"):
        out = out[1:]
    return out


def _runtime_params(obj: Any) -> list[tuple[str, str, Any]]:
    sig = inspect.signature(obj)
    return [(p.name, p.kind.name, p.default) for p in sig.parameters.values() if p.name not in ("self", "cls")]


def _normalise(params: list[tuple[str, str, Any]]) -> list[tuple[str, str, Any]]:
    # pyo3 writes "self, /" for methods: a stub's plain parameters after self are the same
    # call, so positional-only vs positional-or-keyword is compared only where it matters
    # for callers (keyword-only, var-args).
    return [(n, "POSITIONAL_OR_KEYWORD" if k == "POSITIONAL_ONLY" else k, d) for n, k, d in params]


def test_stub_declares_every_export() -> None:
    classes, funcs, names = _stub_defs()
    missing = [n for n in _core_exports() if n not in names]
    assert not missing, f"{PYI.name} does not declare {missing}"
    for n in _core_exports():
        obj = getattr(core, n)
        if inspect.isclass(obj):
            assert n in classes, f"{PYI.name}: {n} is a class in arso._core but not a class in the stub"
        elif callable(obj):
            assert n in funcs, f"{PYI.name}: {n} is a function in arso._core but not a function in the stub"
    # Nothing the stub declares as a runtime class or function is absent from the module
    # (TypedDicts are typing-only helpers and exist only in the stub).
    phantom = [n for n, node in classes.items()
               if not hasattr(core, n) and not any(isinstance(b, ast.Name) and b.id == "TypedDict" for b in node.bases)]
    phantom += [n for n in funcs if not hasattr(core, n)]
    assert not phantom, f"{PYI.name} declares {phantom}, which arso._core does not export"


# Named tuples (``Signals``) have no constructor signature of their own; stubtest checks them.
_CORE_CLASSES = [n for n in _core_exports() if inspect.isclass(getattr(core, n)) and not issubclass(getattr(core, n), tuple)]
_CORE_FUNCS = [n for n in _core_exports() if not inspect.isclass(getattr(core, n)) and callable(getattr(core, n))]


@pytest.mark.parametrize("name", _CORE_CLASSES)
def test_stub_init_matches_text_signature(name: str) -> None:
    classes, _, _ = _stub_defs()
    cls = getattr(core, name)
    assert cls.__text_signature__, f"arso._core.{name} has no __text_signature__"
    node = classes[name]
    init = next((f for f in node.body if isinstance(f, ast.FunctionDef) and f.name == "__new__"), None)
    assert init is not None, f"{PYI.name}: class {name} has no __new__ (PyO3 classes are built by __new__)"
    assert _normalise(_stub_params(init)) == _normalise(_runtime_params(cls)), (
        f"{PYI.name}: {name}.__new__{ast.unparse(init.args)} differs from the runtime {inspect.signature(cls)}")


@pytest.mark.parametrize("name", _CORE_CLASSES)
def test_stub_methods_match_runtime(name: str) -> None:
    classes, _, _ = _stub_defs()
    cls = getattr(core, name)
    node = classes[name]
    stub_members: dict[str, ast.FunctionDef] = {
        f.name: f for f in node.body if isinstance(f, ast.FunctionDef) and not f.name.startswith("_")}
    runtime_members = {m for m in dir(cls) if not m.startswith("_")}
    assert set(stub_members) == runtime_members, (
        f"{PYI.name}: {name} members differ: stub only {sorted(set(stub_members) - runtime_members)}, "
        f"runtime only {sorted(runtime_members - set(stub_members))}")
    for mname, fn in stub_members.items():
        attr = inspect.getattr_static(cls, mname)
        is_prop = any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)
        runtime_is_method = callable(attr) and not inspect.isdatadescriptor(attr)
        assert is_prop != runtime_is_method, f"{PYI.name}: {name}.{mname} is a {'property' if is_prop else 'method'} " \
                                             "in the stub but not in the runtime"
        if runtime_is_method:
            assert _normalise(_stub_params(fn)) == _normalise(_runtime_params(getattr(cls, mname))), (
                f"{PYI.name}: {name}.{mname}{ast.unparse(fn.args)} differs from the runtime "
                f"{inspect.signature(getattr(cls, mname))}")


@pytest.mark.parametrize("name", _CORE_FUNCS)
def test_stub_functions_match_runtime(name: str) -> None:
    _, funcs, _ = _stub_defs()
    assert _normalise(_stub_params(funcs[name])) == _normalise(_runtime_params(getattr(core, name)))


def test_stub_check_catches_a_mismatch() -> None:
    """The stub comparison sees a renamed parameter and a changed default."""
    fn = ast.parse("def __new__(cls, mass: float, bandwidth: float, order: int = 3) -> None: ...").body[0]
    assert isinstance(fn, ast.FunctionDef)
    runtime = _normalise(_runtime_params(core.DisturbanceObserver))
    assert _normalise(_stub_params(fn)) != runtime
    assert [n for n, _, _ in runtime][:2] == ["mass", "force_constant"]
