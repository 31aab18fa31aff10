"""Atomic file output: every file is written under a temporary name and renamed into place, so an
interrupted stage never leaves a file that the next stage or DVC's cache would take for a good one.

Temporary names are ``.<name>.<pid>-<random>.tmp<suffix>`` beside the target. A process killed
mid-write (SIGKILL: no ``finally`` runs) leaves one behind; the next write of the same target removes
every such sibling whose process is gone. Files and folders are created with modes 0666 and 0777 less
the umask, as ``open`` and ``mkdir`` create them (``tempfile``'s 0600 and 0700 would hide outputs
from the group).
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
from pathlib import Path

import numpy as np


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def remove_stale(path) -> list[Path]:
    """Remove the temporary siblings of ``path`` left by dead processes; returns what was removed.
    A name without a process id (written by an older version) counts as stale."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    pat = re.compile(r"\." + re.escape(path.name) + r"\.(?:(\d+)-)?[^.]+\.tmp(\.[^/]*)?")
    removed = []
    for p in path.parent.iterdir():
        m = pat.fullmatch(p.name)
        if m is None or (m.group(1) is not None and _alive(int(m.group(1)))):
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
        removed.append(p)
    return removed


def _temp_name(path: Path, suffix: str) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp{suffix}")


def _new_temp(path: Path, suffix: str, make) -> Path:
    """A fresh temporary sibling of ``path`` created by ``make(tmp)`` (after removing stale ones)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(path)
    while True:
        tmp = _temp_name(path, suffix)
        try:
            make(tmp)
            return tmp
        except FileExistsError:
            continue


def _make_file(tmp: Path) -> None:
    os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))  # the umask applies


@contextlib.contextmanager
def atomic_path(path, suffix: str = ""):
    """Yield a temporary path beside ``path``; on success rename it onto ``path``, else delete it."""
    path = Path(path)
    tmp = _new_temp(path, suffix, _make_file)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def temp_dir(path) -> Path:
    """A new empty temporary folder beside ``path`` (stale ones of dead processes removed first);
    the caller renames it into place or removes it."""
    return _new_temp(Path(path), "", lambda t: os.mkdir(t, 0o777))  # the umask applies


@contextlib.contextmanager
def atomic_dir(path):
    """Yield a temporary directory beside ``path``; on success it replaces ``path`` as a whole."""
    path = Path(path)
    tmp = temp_dir(path)
    try:
        yield tmp
        if path.exists():
            old = path.with_name(f".{path.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def scratch_dir(path):
    """Yield a temporary directory beside ``path`` (named as :func:`atomic_dir`'s), removed on leaving."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_dir(path)
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(path, obj) -> None:
    """Write ``obj`` as indented JSON, atomically (numpy scalars and arrays allowed)."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=False, default=_default) + "\n")


def write_text(path, text: str) -> None:
    """Write ``text`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_parquet(path, table) -> None:
    """Write a pyarrow ``table`` (with its schema and metadata) to parquet, atomically."""
    import pyarrow.parquet as pq

    with atomic_path(path, ".parquet") as tmp:
        pq.write_table(table, tmp, compression="zstd")


def combine_parquet(path, parts, schema, row_group_rows: int = 1 << 16) -> int:
    """Concatenate the parquet files ``parts`` (in this order, each of ``schema``) into ``path``, atomically,
    holding about one row group (``row_group_rows`` rows) at a time; returns the number of rows. The bytes
    depend only on the parts' contents and order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 0
    with atomic_path(path, ".parquet") as tmp, pq.ParquetWriter(tmp, schema, compression="zstd") as w:
        buf, rows = [], 0
        for part in parts:
            t = pq.read_table(part, schema=schema)
            buf.append(t)
            rows += t.num_rows
            if rows >= row_group_rows:
                w.write_table(pa.concat_tables(buf), row_group_size=row_group_rows)
                n, buf, rows = n + rows, [], 0
        if buf or n == 0:
            w.write_table(pa.concat_tables(buf) if buf else schema.empty_table(), row_group_size=row_group_rows)
            n += rows
    return n


def write_npz(path, **arrays) -> None:
    """Write compressed ``.npz`` arrays atomically."""
    with atomic_path(path, ".npz") as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)


# ------------------------------------------------------------------ silhouette (mask) files
def save_masks(path, masks) -> None:
    """Write bool masks (T, H, W) as ``np.packbits`` along the last axis plus ``shape``, atomically."""
    write_npz(path, **pack_masks(masks, path))


def pack_masks(masks, what="masks") -> dict:
    """The arrays :func:`save_masks` writes for bool masks (T, H, W) (to ship them 8x smaller)."""
    masks = np.asarray(masks)
    if masks.ndim != 3:
        raise ValueError(f"{what}: masks must be (T, H, W), got shape {masks.shape}")
    return {"masks": np.packbits(masks.astype(bool), axis=-1), "shape": np.asarray(masks.shape, dtype=np.int64)}


def load_masks(path) -> np.ndarray:
    """Read a mask file of :func:`save_masks` -> bool (T, H, W); errors name the file and the problem."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: silhouette file not found")
    try:
        with np.load(path, allow_pickle=False) as z:
            if "masks" not in z or "shape" not in z:
                raise ValueError(f"{path}: not a silhouette file (needs arrays 'masks' and 'shape', "
                                 f"has {sorted(z.files)})")
            packed, shape = z["masks"], tuple(int(s) for s in z["shape"])
    except ValueError:
        raise
    except Exception as e:  # zip/npy corruption
        raise ValueError(f"{path}: unreadable silhouette file ({type(e).__name__}: {e})") from None
    if len(shape) != 3 or packed.ndim != 3 or packed.shape[:2] != shape[:2] \
            or packed.shape[2] != (shape[2] + 7) // 8:
        raise ValueError(f"{path}: packed masks {packed.shape} do not match shape {shape}")
    return np.unpackbits(packed, axis=-1, count=shape[2]).astype(bool)
