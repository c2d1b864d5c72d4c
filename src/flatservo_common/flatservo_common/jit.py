"""The compiled core's one rule for compiling: `kernel`, numba's njit with a cache that cannot go stale. No ROS.

A kernel is a plain Python function of floats, ints, tuples and numpy arrays, compiled by numba
(`nopython`, `fastmath` off: IEEE arithmetic in the order written, no fused multiply-adds, so a
kernel gives the same bits as the same function run by CPython; tests/test_kernels.py checks it).

Caching: numba caches a compiled function next to a stamp of *its own* source file (mtime and
size) and does not see changes in anything the function uses from other files. So here:

- each kernel module's cache lives in a directory named after the SHA-256 of the bytes of that file
  *and of every flatservo module it imports, transitively* (read from the sources' import
  statements, `module_files`), under `FLATSERVO_JIT_CACHE` (default `~/.cache/flatservo/numba`):
  a change in any file a kernel could take code or a constant from is a new directory, whatever
  the files' mtimes and sizes, so stale machine code is never loaded;
- so a kernel module takes what its kernels use by `import` / `from ... import` statements (not by
  `importlib`), which is what `module_files` reads; tests/test_kernels.py checks that a kernel whose
  imported kernel changed (same size, same mtime) is compiled again, not loaded stale.

`FLATSERVO_JIT=0` runs the same functions uncompiled, by CPython (for a debugger or a profiler that
should see inside them; it is slower, not different).
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import os
import sys
from pathlib import Path

ENABLED = os.environ.get("FLATSERVO_JIT", "1") != "0"


def cache_root() -> Path:
    """Where compiled kernels are cached (FLATSERVO_JIT_CACHE, else ~/.cache/flatservo/numba)."""
    env = os.environ.get("FLATSERVO_JIT_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "flatservo" / "numba"


def _imported_modules(path: Path, module: str) -> set[str]:
    """The flatservo modules a source file (the module named `module`) imports at any level (absolute and
    relative imports)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[:len(parts) - node.level + 1]
                base = ".".join(p for p in (*parts, base) if p)
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)  # `from pkg import module`
    return {m for m in out if m.split(".")[0].startswith("flatservo")}


def module_files(module_file: str | os.PathLike, module: str) -> list[Path]:
    """The file of `module` itself and every flatservo module's file it imports, transitively (sorted)."""
    seen, todo = set(), [(Path(module_file).resolve(), module)]
    while todo:
        path, name = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for imported in _imported_modules(path, name):
            try:
                spec = importlib.util.find_spec(imported)
            except (ImportError, ValueError):  # `from pkg import function`: not a module
                continue
            if spec is not None and spec.origin and spec.origin.endswith(".py"):
                todo.append((Path(spec.origin).resolve(), imported))
    return sorted(seen)


def source_digest(module_file: str | os.PathLike, module: str) -> str:
    """The first 16 hex digits of the SHA-256 over module_files' names and bytes: its cache directory's name."""
    h = hashlib.sha256()
    for path in module_files(module_file, module):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_dir_for(module_file: str | os.PathLike, module: str) -> Path:
    return cache_root() / f"{Path(module_file).stem}-{source_digest(module_file, module)}"


_DIRS: dict[str, str | None] = {}  # module file -> its cache directory (one digest a module a process; None: no cache)


def kernel(fn):
    """Compile `fn` with numba (nopython, fastmath off, cached by its module's content hash), or return it
    unchanged with FLATSERVO_JIT=0."""
    if not ENABLED:
        return fn
    import numba
    from numba.core import config

    module_file = sys.modules[fn.__module__].__file__
    if module_file not in _DIRS:
        d = cache_dir_for(module_file, fn.__module__)
        try:
            d.mkdir(parents=True, exist_ok=True)
            _DIRS[module_file] = str(d) if os.access(d, os.W_OK) else None
        except OSError:
            _DIRS[module_file] = None
    if _DIRS[module_file] is None:  # not writable: compile in every process rather than let numba fall back to its
        return numba.njit(cache=False, fastmath=False, nogil=True)(fn)  # __pycache__ cache, which can go stale
    saved = config.CACHE_DIR
    config.CACHE_DIR = _DIRS[module_file]  # read once, when the dispatcher's cache locator is made
    try:
        return numba.njit(cache=True, fastmath=False, nogil=True)(fn)
    finally:
        config.CACHE_DIR = saved
