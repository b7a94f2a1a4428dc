"""The state of a running time loop as data: what a restart file holds (issue 15).

:func:`capture` turns the mutable object graph of a time loop (the loop, the coupling and
its held slices, the mesh model's tooth-pair state, the slice-state buffers, the compiled
step's scalars and work arrays) into plain data: a JSON tree and a list of numpy arrays.
:func:`restore` writes that data back into a loop built afresh from the same input, so
that the restored loop continues exactly as the captured one would have: bit for bit on
the same machine and thread count (tests/test_restart.py).

What is *not* captured, because the resumed run rebuilds it from the same input and it does
not change during a run: the integrator and its settings, the problem (M, C, K, forces,
load law), the modal basis and the step map (``static`` objects). Arrays that belong to
them (``cp.Phi`` is the basis's Phi) are stored as a reference to the fresh object's array.
Functions, methods and compiled-code objects are kept from the fresh loop; attributes
listed in a class's ``_snapshot_reset`` are left as the fresh object has them (caches that
are rebuilt on first use).

Identity is preserved: an object or array reached by two paths is stored once, and views
are stored as (root array, byte offset, shape, strides), so that ``g_u`` stays the view of
its row of ``Z`` and the mesh model's list of written buffers still holds the buffers
themselves. Reading executes no code from the data: the tree names classes, and only
classes of ``planetflex`` are looked up (and created with ``__new__``, never called).
"""

from __future__ import annotations

import importlib
import types
from typing import Any

import numpy as np

from planetflex.errors import SimulationError

#: types whose values are taken from the fresh loop (code, not state)
_CODE = (types.FunctionType, types.MethodType, types.BuiltinFunctionType,
         types.BuiltinMethodType, type, types.ModuleType)

_MISSING = object()


def _root(a: np.ndarray) -> np.ndarray:
    """The array that owns ``a``'s memory (``a`` itself if it owns it)."""
    while isinstance(a.base, np.ndarray):
        a = a.base
    return a


def _addr(a: np.ndarray) -> int:
    return int(a.__array_interface__["data"][0])


def _is_code(v: Any) -> bool:
    if isinstance(v, _CODE):
        return True
    mod = type(v).__module__ or ""
    return mod.startswith(("numba", "_nrt_python", "llvmlite", "threading", "_thread"))


class _Encoder:
    """One capture: objects and arrays numbered as first met (module docstring)."""

    def __init__(self, static: dict[str, Any]) -> None:
        self.roots: list[np.ndarray] = []
        self._root_ids: dict[int, int] = {}
        self._oid: dict[int, int] = {}
        self._keep_alive: list[Any] = []
        self._static_obj = {id(v) for v in static.values()}
        self._static_arr: dict[int, str] = {}
        for name, obj in static.items():       # the arrays the static objects own
            for k, v in getattr(obj, "__dict__", {}).items():
                if isinstance(v, np.ndarray):
                    self._static_arr.setdefault(id(v), f"{name}.{k}")

    def _new_oid(self, v: Any) -> int:
        n = len(self._oid)
        self._oid[id(v)] = n
        self._keep_alive.append(v)
        return n

    def encode(self, v: Any) -> Any:
        """The JSON node of ``v``."""
        if v is None or isinstance(v, (bool, str)):
            return v
        if isinstance(v, int) and not isinstance(v, np.integer):
            return v
        if isinstance(v, float):
            return {"f": v.hex()}
        if isinstance(v, np.generic):
            val: Any = float(v).hex() if isinstance(v, np.floating) else v.item()
            return {"np": v.dtype.str, "v": val}
        if isinstance(v, bytes):
            return {"b": v.hex()}
        if id(v) in self._oid:
            return {"ref": self._oid[id(v)]}
        if isinstance(v, np.ndarray):
            return self._array(v)
        if id(v) in self._static_obj or _is_code(v):
            return {"keep": 1}
        oid = self._new_oid(v)
        if isinstance(v, list):
            return {"list": [self.encode(x) for x in v], "oid": oid}
        if isinstance(v, tuple):
            return {"tuple": [self.encode(x) for x in v], "oid": oid}
        if isinstance(v, (set, frozenset)):
            return {"set": sorted(self.encode(x) for x in v), "oid": oid}
        if isinstance(v, dict):
            return {"dict": [[self.encode(k), self.encode(x)] for k, x in v.items()],
                    "oid": oid}
        return self._object(v, oid)

    def _array(self, a: np.ndarray) -> Any:
        if a.dtype.hasobject:
            raise SimulationError("a restart file cannot hold an object array")
        path = self._static_arr.get(id(a))
        if path is not None:
            return {"static": path}
        oid = self._new_oid(a)
        r = _root(a)
        k = self._root_ids.get(id(r))
        if k is None:
            k = self._root_ids[id(r)] = len(self.roots)
            self.roots.append(r)
            self._keep_alive.append(r)
        return {"a": k, "off": _addr(a) - _addr(r), "shape": list(a.shape),
                "strides": list(a.strides), "dtype": a.dtype.str, "oid": oid}

    def _object(self, v: Any, oid: int) -> Any:
        cls = type(v)
        if not (cls.__module__ or "").startswith("planetflex."):
            raise SimulationError(f"a restart file cannot hold a {cls.__module__}."
                                  f"{cls.__qualname__} (not planetflex state)")
        reset = set(getattr(cls, "_snapshot_reset", ()))
        names = dict(getattr(v, "__dict__", {}))
        for slot in getattr(cls, "__slots__", ()):
            if hasattr(v, slot):
                names[slot] = getattr(v, slot)
        attrs = {k: ({"keep": 1} if k in reset else self.encode(x)) for k, x in names.items()}
        return {"obj": f"{cls.__module__}:{cls.__qualname__}", "attrs": attrs, "oid": oid}


def capture(root: Any, static: dict[str, Any]) -> tuple[Any, list[np.ndarray]]:
    """The data of ``root``'s object graph (module docstring): ``(tree, arrays)``;
    ``static`` names the objects the resumed run rebuilds (not captured)."""
    enc = _Encoder(static)
    tree = enc.encode(root)
    return tree, [np.ascontiguousarray(r) if not (r.flags.c_contiguous or r.flags.f_contiguous)
                  else r for r in enc.roots]


class _Decoder:
    def __init__(self, arrays: list[np.ndarray], static: dict[str, Any]) -> None:
        self.arrays = arrays
        self.static = static
        self.objs: dict[int, Any] = {}
        self._roots: dict[int, np.ndarray] = {}

    def decode(self, node: Any, fresh: Any) -> Any:
        if node is None or isinstance(node, (bool, int, str)):
            return node
        if "f" in node:
            return float.fromhex(node["f"])
        if "np" in node:
            dt = np.dtype(node["np"])
            return dt.type(float.fromhex(node["v"]) if dt.kind == "f" else node["v"])
        if "b" in node:
            return bytes.fromhex(node["b"])
        if "ref" in node:
            return self.objs[node["ref"]]
        if "keep" in node:
            return fresh                   # (_MISSING: the fresh object has none either)
        if "static" in node:
            obj: Any = self.static
            head, *rest = node["static"].split(".")
            obj = self.static[head]
            for name in rest:
                obj = getattr(obj, name)
            return obj
        if "a" in node:
            return self._array(node, fresh)
        return self._container(node, fresh)

    def _container(self, node: dict[str, Any], fresh: Any) -> Any:
        oid = node["oid"]
        if "list" in node:
            out: list[Any] = []
            self.objs[oid] = out
            olist: list[Any] = fresh if isinstance(fresh, list) else []
            out.extend(self.decode(x, olist[i] if i < len(olist) else _MISSING)
                       for i, x in enumerate(node["list"]))
            return out
        if "tuple" in node:
            otup: tuple[Any, ...] = fresh if isinstance(fresh, tuple) else ()
            t = tuple(self.decode(x, otup[i] if i < len(otup) else _MISSING)
                      for i, x in enumerate(node["tuple"]))
            self.objs[oid] = t
            return t
        if "set" in node:
            s = {self.decode(x, _MISSING) for x in node["set"]}
            self.objs[oid] = s
            return s
        if "dict" in node:
            d: dict[Any, Any] = {}
            self.objs[oid] = d
            odict: dict[Any, Any] = fresh if isinstance(fresh, dict) else {}
            for kn, vn in node["dict"]:
                k = self.decode(kn, _MISSING)
                d[k] = self.decode(vn, odict.get(k, _MISSING) if _hashable(k) else _MISSING)
            return d
        return self._object(node, fresh)

    def _object(self, node: dict[str, Any], fresh: Any) -> Any:
        module, _, qual = node["obj"].partition(":")
        if not module.startswith("planetflex."):
            raise SimulationError(f"the restart file names {node['obj']!r}, not a planetflex "
                                  f"class")
        if fresh is not _MISSING and f"{type(fresh).__module__}:{type(fresh).__qualname__}" \
                == node["obj"]:
            target = fresh
        else:
            cls: Any = importlib.import_module(module)
            for name in qual.split("."):
                cls = getattr(cls, name)
            target = cls.__new__(cls)
        self.objs[node["oid"]] = target
        attrs = node["attrs"]
        reset = set(getattr(type(target), "_snapshot_reset", ()))
        old = dict(getattr(target, "__dict__", {}))
        for k, vn in attrs.items():
            value = self.decode(vn, getattr(target, k, _MISSING))
            if value is not _MISSING:
                object.__setattr__(target, k, value)
        for k in old:                      # attributes the captured object did not have
            if k not in attrs and k not in reset:
                object.__delattr__(target, k)
        return target

    def _array(self, node: dict[str, Any], fresh: Any) -> np.ndarray:
        k = node["a"]
        saved = self.arrays[k]
        dt = np.dtype(node["dtype"])
        shape, strides, off = tuple(node["shape"]), tuple(node["strides"]), node["off"]
        root = self._roots.get(k)
        if root is None:
            root = self._fresh_root(saved, fresh, dt, shape, strides, off)
            self._roots[k] = root
        if isinstance(fresh, np.ndarray) and _root(fresh) is root and fresh.dtype == dt \
                and fresh.shape == shape and fresh.strides == strides \
                and _addr(fresh) - _addr(root) == off:
            view = fresh
        elif off == 0 and root.dtype == dt and root.shape == shape and root.strides == strides:
            view = root
        else:
            view = np.ndarray(shape, dt, buffer=root.reshape(-1, order="A").view(np.uint8)
                              if root.ndim else root.reshape(1).view(np.uint8),
                              offset=off, strides=strides)
        self.objs[node["oid"]] = view
        return view

    @staticmethod
    def _fresh_root(saved: np.ndarray, fresh: Any, dt: np.dtype[Any], shape: tuple[int, ...],
                    strides: tuple[int, ...], off: int) -> np.ndarray:
        """The fresh loop's own array if it has the captured one's layout (written in place,
        so that whatever else refers to it follows), else a copy of the captured array."""
        if isinstance(fresh, np.ndarray):
            r = _root(fresh)
            if r.dtype == saved.dtype and r.shape == saved.shape and r.strides == \
                    saved.strides and r.flags.writeable:
                np.copyto(r, saved)
                return r
        return np.array(saved, copy=True, order="K")


def _hashable(k: Any) -> bool:
    try:
        hash(k)
    except TypeError:
        return False
    return True


def restore(root: Any, tree: Any, arrays: list[np.ndarray], static: dict[str, Any]) -> Any:
    """Write the captured data ``(tree, arrays)`` into ``root`` (a loop built afresh from the
    same input, started); returns ``root``."""
    dec = _Decoder(arrays, static)
    out = dec.decode(tree, root)
    if out is not root:
        raise SimulationError("the restart file does not fit this run (another kind of loop)")
    return out
