"""Files: atomic writes, so that an interruption never leaves a half-written result."""
from __future__ import annotations

import json
import os
import pathlib
import tempfile

import numpy as np


def json_default(o, fallback=None):
    """``json.dumps(default=...)`` for numpy scalars and arrays, sets and tuples.

    Parameters
    ----------
    o : object
        What `json` could not serialise.
    fallback : callable, optional
        ``fallback(o)`` for any other object (e.g. ``str``).

    Returns
    -------
    int, float or list

    Raises
    ------
    TypeError
        Another object and no ``fallback``.
    """
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (set, tuple)):
        return list(o)
    if fallback is not None:
        return fallback(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def atomic_write_bytes(path, data: bytes) -> pathlib.Path:
    """Write ``data`` to ``path`` atomically.

    The bytes go to a temporary file in the same folder, are flushed and fsynced, and
    `os.replace` puts it in place: readers (and a run killed mid-write) see either the old
    file or the whole new one. The file gets the mode an ordinary ``open()`` would give.

    Parameters
    ----------
    path : str or path-like
        Parent folders are created.
    data : bytes

    Returns
    -------
    pathlib.Path
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp creates the file 0600; give it the mode an ordinary open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_json(path, obj, indent: int = 2) -> pathlib.Path:
    """Serialise ``obj`` as JSON and write it atomically (`atomic_write_bytes`).

    Parameters
    ----------
    path : str or path-like
    obj : JSON-able
        numpy scalars and arrays, sets and tuples allowed (`json_default`).
    indent : int

    Returns
    -------
    pathlib.Path
    """
    text = json.dumps(obj, indent=indent, default=json_default, sort_keys=False)
    return atomic_write_bytes(path, (text + "\n").encode("utf-8"))


def atomic_savefig(fig, path, **kwargs) -> pathlib.Path:
    """Save a matplotlib figure atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or path-like
        Its suffix gives the format (default png).
    **kwargs
        Passed to ``fig.savefig`` (``dpi``, ``bbox_inches``, ...).

    Returns
    -------
    pathlib.Path
    """
    import io

    path = pathlib.Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", **kwargs)
    return atomic_write_bytes(path, buf.getvalue())
