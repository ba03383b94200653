"""The on-disk cache of reduced bodies, keyed by a SHA-256 of the reduction's inputs.

An entry is two files in the cache folder: ``<key>.npz`` (the arrays of the
:class:`~machdyn.reduced.ReducedBody`, no pickles) and ``<key>.json`` (the names of the node
sets, the source, what the key was made of, and the SHA-256 of the ``.npz`` bytes). Both are
written atomically (a temporary file in the folder, then a rename); an entry whose JSON or
``.npz`` cannot be read, whose checksum differs, or whose body fails
:func:`~machdyn.reduced.check_reduced` is not trusted: the body is reduced again and the
entry rewritten.

The folder is the one given, else ``$MACHDYN_CACHE/reduced``, else
``$XDG_CACHE_HOME/machdyn/reduced`` (``~/.cache/machdyn/reduced``); never the current
directory.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import warnings
from pathlib import Path

import numpy as np

from ..errors import MachdynError
from ..io.atomic import write_bytes, write_text
from ..reduced import ReducedBody, check_reduced

#: The version of the reduction's numbers; part of every key (change it whenever a change
#: of the code changes the reduced matrices).
REDUCTION_VERSION = "fe-cb-3"


def cache_folder(cache: str | Path | bool | None = None) -> Path | None:
    """The folder of the cache: ``cache`` if it is a path, None (no caching) if it is
    False, else the default (module notes)."""
    if cache is False:
        return None
    if cache is not None and cache is not True:
        return Path(cache)
    root = os.environ.get("MACHDYN_CACHE")
    if root:
        return Path(root) / "reduced"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "machdyn" / "reduced"


def _feed(h, value) -> None:
    """Feed ``value`` (nested dicts, lists, numbers, strings, arrays) to the hash ``h``
    unambiguously (type tags and lengths; floats exactly)."""
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        h.update(f"a{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    elif isinstance(value, dict):
        h.update(f"d{len(value)}".encode())
        for k in sorted(value):
            _feed(h, str(k))
            _feed(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(f"l{len(value)}".encode())
        for v in value:
            _feed(h, v)
    elif isinstance(value, bool) or value is None:
        h.update(f"b{value!r}".encode())
    elif isinstance(value, (int, np.integer)):
        h.update(f"i{int(value)}".encode())
    elif isinstance(value, (float, np.floating)):
        h.update(f"f{float(value).hex()}".encode())
    elif isinstance(value, (str, bytes)):
        b = value.encode() if isinstance(value, str) else value
        h.update(f"s{len(b)}:".encode())
        h.update(b)
    else:
        raise TypeError(f"cannot hash {type(value).__name__}")


def digest(value) -> str:
    """SHA-256 (hex) of a nested structure of plain values and arrays."""
    h = hashlib.sha256()
    _feed(h, value)
    return h.hexdigest()


def file_digest(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes and its suffix (which selects the reader)."""
    h = hashlib.sha256(Path(path).suffix.lower().encode() + b"\0")
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _arrays(body: ReducedBody) -> dict:
    out = {"K": body.K, "M": body.M, "nodes": body.nodes,
           "node_ids": np.asarray(body.node_ids, np.int64),
           "dofs_per_node": np.int64(body.dofs_per_node), "n_modes": np.int64(body.n_modes),
           "mass": np.float64(body.mass), "centre": body.centre, "inertia": body.inertia}
    if body.surface is not None:
        out["surface_points"], out["surface_triangles"] = body.surface
    if body.modal_damping is not None:
        out["modal_damping"] = body.modal_damping
    for i, idx in enumerate(body.node_sets.values()):
        out[f"set{i}"] = np.asarray(idx, np.int64)
    return out


def store(folder: Path, key: str, body: ReducedBody, inputs: dict) -> Path | None:
    """Write ``body`` as the entry ``key`` of ``folder``; returns the ``.npz`` path, or None
    (with a warning) if the folder cannot be written: caching is an optimisation."""
    buf = io.BytesIO()
    np.savez(buf, **_arrays(body))
    data = buf.getvalue()
    meta = {"key": key, "version": REDUCTION_VERSION, "npz_sha256": hashlib.sha256(data)
            .hexdigest(), "node_sets": list(body.node_sets), "source": body.source,
            "patches": [dict(p) for p in body.patches], "inputs": inputs}
    npz = folder / f"{key}.npz"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        write_bytes(npz, data)
        write_text(folder / f"{key}.json", json.dumps(meta, indent=1) + "\n")
    except (OSError, MachdynError) as exc:
        warnings.warn(f"cannot cache the reduced body in {str(folder)!r}: {exc}",
                      stacklevel=3)
        return None
    return npz


def load(folder: Path, key: str) -> ReducedBody | None:
    """The cached body of ``key``, or None if there is none or it cannot be trusted."""
    npz, js = folder / f"{key}.npz", folder / f"{key}.json"
    try:
        meta = json.loads(js.read_text(encoding="utf-8"))
        data = npz.read_bytes()
        if meta.get("key") != key or meta.get("npz_sha256") != hashlib.sha256(data).hexdigest():
            return None
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            a = {name: z[name] for name in z.files}
        names = list(meta["node_sets"])
        surface = ((a["surface_points"], a["surface_triangles"])
                   if "surface_points" in a else None)
        body = ReducedBody(
            nodes=a["nodes"], node_ids=tuple(int(i) for i in a["node_ids"]),
            dofs_per_node=int(a["dofs_per_node"]), n_modes=int(a["n_modes"]), K=a["K"],
            M=a["M"], mass=float(a["mass"]), centre=a["centre"], inertia=a["inertia"],
            node_sets={n: tuple(int(i) for i in a[f"set{i}"]) for i, n in enumerate(names)},
            modal_damping=a.get("modal_damping"), surface=surface,
            source=f"{meta['source']} (cached in {npz})",
            patches=tuple(dict(p) for p in meta.get("patches", [])))
        check_reduced(body, where=str(npz))
    except (OSError, ValueError, KeyError, TypeError, EOFError, MachdynError):
        return None
    except Exception:  # zipfile.BadZipFile and whatever else a damaged file gives
        return None
    return body
