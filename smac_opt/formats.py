"""Reading and writing structures: .npy, our JSON, MagicaVoxel .vox, STL/OBJ meshes.

`load_structure` is the one entry point the CLI uses: it takes a built-in
name (see `smac_opt.structures`) or a file path and always returns a
`Structure` or raises `InvalidStructureError` / `UnknownNameError` naming the
problem. Writers go through `atomic_write`, so a failed write never leaves a
half-written file (nor a folder made for it).

Readers trust nothing in a file: sizes are bounded before anything is
allocated (`MAX_JSON_BYTES`, `MAX_VOX_BYTES`, `MAX_MESH_BYTES`, a .npy's
header against `lattice.MAX_CELLS` and the bytes present), walks only move
forward (`MAX_VOX_CHUNKS`), numbers must be finite and coordinates within
`lattice.MAX_COORDINATE`. Every malformed file is one `InvalidStructureError`.

JSON format (``.json``), z up, cells in lattice units::

    {"format": "smac_opt.structure", "version": 1,
     "name": "arch", "cells": [[0, 0, 0], [0, 0, 1], ...]}

MagicaVoxel (``.vox``, z up) is parsed here rather than with a library: the
only Python package for it (py-vox-io 0.1) has had no release since 2017,
and the part we need (SIZE + XYZI chunks) is 40 lines.
"""

from __future__ import annotations

import json
import math
import os
import struct
import tempfile
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

import numpy as np

from .errors import InvalidInputError, InvalidStructureError, SmacError
from .lattice import MAX_CELLS, MAX_COORDINATE, Structure

JSON_FORMAT = "smac_opt.structure"
JSON_VERSION = 1
FILE_TYPES = (".npy", ".json", ".vox", ".stl", ".obj")

MAX_JSON_BYTES = 32 * 2**20
"""Largest JSON file read (about 1.5 million cells); bigger grids belong in a .npy."""
MAX_VOX_BYTES = 128 * 2**20
"""Largest .vox read: a full 256^3 MagicaVoxel model is 64 MiB of voxels."""
MAX_VOX_CHUNKS = 65_536
"""Most chunks walked in one .vox file (a single-model file has a few hundred)."""
MAX_MESH_BYTES = 256 * 2**20
"""Largest STL/OBJ file read."""
MAX_MESH_CELLS = 10**7
"""Most cell centres tested against a mesh (the inside test takes about 2 s per million)."""
NAME_MAX = 255
"""Longest file name (bytes) on the file systems we write to."""
PATH_MAX = 4096


@contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path``; rename it over ``path`` only on success.

    The path is checked first (`check_output_file`); folders it needs are made
    and removed again if the write fails, so a failed or interrupted write
    (Ctrl-C included) leaves the file system as it was. Path problems raise
    `InvalidInputError`; a failing disk raises `SmacError`.
    """
    target = Path(path)
    check_output_file(target)
    made = _make_folders(target.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name[:64]}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        _remove_folders(made)
        raise InvalidInputError(f"cannot write {target}: {_reason(exc)}") from None
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:
            yield fh
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, target)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        _remove_folders(made)
        if isinstance(exc, OSError):
            raise SmacError(f"cannot write {target}: {_reason(exc)}") from None
        raise


def check_output_file(path: str | os.PathLike, what: str = "output") -> Path:
    """Refuse, before any work, an output file path that cannot be written.

    Catches an existing folder or device at the path, a name or path too
    long, a regular file where a folder is needed, and a folder that cannot
    be written in (read-only, no permission, /proc); writes nothing.
    """
    target = Path(path)
    if target.name in ("", ".", ".."):
        raise InvalidInputError(f"{what} {target}: not a file name")
    kind = _kind(target, what)
    if kind == "dir":
        raise InvalidInputError(f"{what} {target} is an existing folder; give a file name")
    if kind not in (None, "file"):
        raise InvalidInputError(f"{what} {target} exists and is not a regular file")
    _check_folder_chain(target.parent, target, what)
    return target


def check_output_folder(path: str | os.PathLike, what: str = "output folder") -> Path:
    """Refuse, before any work, an output folder that cannot be made or written in; writes nothing."""
    target = Path(path)
    kind = _kind(target, what)
    if kind not in (None, "dir"):
        raise InvalidInputError(f"{what} {target} is a file; give a folder")
    _check_folder_chain(target, target, what)
    return target


def _check_folder_chain(folder: Path, target: Path, what: str) -> None:
    """Every name short enough, the nearest existing ancestor a writable folder."""
    if len(os.fsencode(os.path.abspath(target))) > PATH_MAX:
        raise InvalidInputError(f"{what} path is longer than {PATH_MAX} bytes")
    for part in target.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise InvalidInputError(f"{what} {_short(str(target))}: the name {_short(part, 40)} is "
                                    f"{len(os.fsencode(part))} bytes, over the limit of {NAME_MAX}")
    existing = folder
    while _kind(existing, what) is None and existing != existing.parent:
        existing = existing.parent
    kind = _kind(existing, what)
    if kind != "dir":
        raise InvalidInputError(f"{what} {target}: {existing} is a file, not a folder")
    try:  # os.access says yes to root on read-only file systems and /proc; a real probe does not
        fd, probe = tempfile.mkstemp(prefix=".smac-probe.", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InvalidInputError(f"{what} {target}: cannot write in {existing} ({_reason(exc)})") from None


def _kind(path: Path, what: str = "file") -> str | None:
    """'file', 'dir', 'other' or None (nothing there); a path the system refuses is bad input."""
    try:
        st = path.stat()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except ValueError:  # an embedded NUL
        raise InvalidInputError(f"{what} {path!r}: not a valid path") from None
    except OSError as exc:
        raise InvalidInputError(f"{what} {_short(str(path))}: {_reason(exc)}") from None
    import stat

    return "file" if stat.S_ISREG(st.st_mode) else "dir" if stat.S_ISDIR(st.st_mode) else "other"


def _make_folders(folder: Path) -> list[Path]:
    """mkdir -p ``folder``; returns the folders made, deepest first."""
    missing = []
    while _kind(folder) is None and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    made = []
    for f in reversed(missing):
        try:
            f.mkdir()
        except FileExistsError:
            continue
        except OSError as exc:
            _remove_folders(made[::-1])
            raise InvalidInputError(f"cannot make folder {f}: {_reason(exc)}") from None
        made.append(f)
    return made[::-1]


def _remove_folders(folders: list[Path]) -> None:
    for f in folders:
        try:
            f.rmdir()
        except OSError:
            return


def _reason(exc: OSError) -> str:
    """"file name too long", "permission denied" ...: the system's reason without the errno."""
    return exc.strerror.lower() if exc.strerror else str(exc)


def _short(text: str, limit: int = 80) -> str:
    """``repr`` cut to ``limit`` characters, for echoing user input in one line."""
    r = repr(text) if not isinstance(text, str) else text
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_bounded(path: str | os.PathLike, limit: int, what: str = "file") -> bytes:
    """The bytes of ``path``, refusing files over ``limit`` bytes (read without trusting the size on disk)."""
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise InvalidStructureError(f"{what} is larger than the limit of {limit // 2**20} MiB")
    return data


def parse_json_bytes(data: bytes, what: str = "JSON") -> object:
    """Strict JSON from bytes: UTF-8, no NaN/Infinity, a clear error for deep nesting or huge numbers."""
    try:
        text = data.decode("utf-8-sig")  # a byte-order mark from a Windows editor is fine
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
                                ) from None

    def no_constants(name: str):
        raise ValueError(f"{name} is not a JSON number")

    try:
        return json.loads(text, parse_constant=no_constants)
    except RecursionError:
        raise InvalidInputError(f"{what} is nested too deeply") from None
    except ValueError as exc:
        if "integer string conversion" in str(exc):
            raise InvalidInputError(f"{what} holds an integer of more than 4,300 digits") from None
        raise InvalidInputError(f"invalid JSON in {what} ({_short(str(exc), 160)})") from None


# ---- dispatch ---------------------------------------------------------------
def load_structure(source: str | os.PathLike, *, up_axis: int | None = None,
                   pitch: float = 1.0) -> Structure:
    """A built-in structure by name, or a structure read from a file.

    ``up_axis`` (.npy and meshes) names the array/mesh axis that points up;
    default 2. ``pitch`` (meshes) is the block side in mesh units. Both are
    checked before anything is read, whatever the source.
    """
    from . import structures

    _check_pitch(pitch)
    if up_axis is not None and (isinstance(up_axis, bool) or up_axis not in (0, 1, 2)):
        raise InvalidStructureError(f"up_axis must be 0, 1 or 2, got {up_axis!r}")
    text = os.fspath(source)
    path = Path(text)
    if path.suffix.lower() not in FILE_TYPES and _kind(path, "structure") is None:
        built = structures.get(text)
        if up_axis is not None:
            raise InvalidStructureError(f"built-in {text!r} is z-up already; --up-axis applies to .npy and mesh files")
        return built
    return read_structure(path, up_axis=up_axis, pitch=pitch)


WRITERS = (".npy", ".json", ".vox")
"""File types `save_structure` writes (meshes are read, not written)."""


def check_save(path: str | os.PathLike, up_axis: int | None = None) -> Path:
    """Refuse a path `save_structure` cannot write (type, up axis, the place), before any work."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in WRITERS:
        raise InvalidInputError(f"{_short(str(path))}: cannot write {_short(suffix, 20) or '(no suffix)'!r}; "
                                f"expected one of {', '.join(WRITERS)}")
    if up_axis is not None and (isinstance(up_axis, bool) or up_axis not in (0, 1, 2)):
        raise InvalidInputError(f"up_axis must be 0, 1 or 2, got {up_axis!r}")
    if up_axis is not None and suffix != ".npy":
        raise InvalidInputError(f"{_short(str(path))}: {suffix} files are always z-up; --up-axis applies to .npy")
    return check_output_file(path)


def save_structure(structure: Structure, path: str | os.PathLike, *, up_axis: int | None = None,
                   name: str | None = None) -> Path:
    """Write ``structure`` to a .npy (with ``up_axis``, default 2), .json (with ``name``) or .vox file,
    atomically; returns the path."""
    path = check_save(path, up_axis)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        write_npy(structure, path, up_axis=2 if up_axis is None else up_axis)
    elif suffix == ".json":
        write_json(structure, path, name)
    else:
        write_vox(structure, path)
    return path


def _check_pitch(pitch: float) -> None:
    try:
        ok = math.isfinite(pitch) and pitch > 0
    except TypeError:
        ok = False
    if not ok:
        raise InvalidStructureError(f"pitch must be a positive number of mesh units, got {pitch!r}")


def read_structure(path: str | os.PathLike, *, up_axis: int | None = None,
                   pitch: float = 1.0) -> Structure:
    """Read a structure from a .npy, .json, .vox, .stl or .obj file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FILE_TYPES:
        raise InvalidStructureError(
            f"{_short(str(path))}: unsupported file type {_short(suffix, 20) or '(none)'!r}; "
            f"expected one of {', '.join(FILE_TYPES)}"
        )
    try:
        kind = _kind(path)
    except InvalidInputError as exc:
        raise InvalidStructureError(str(exc)) from None
    if kind != "file":
        where = {None: "no such file", "dir": "is a folder, not a file"}.get(kind, "not a regular file")
        raise InvalidStructureError(f"{_short(str(path))}: {where}")
    if up_axis is not None and suffix in (".json", ".vox"):
        raise InvalidStructureError(f"{path}: {suffix} files are always z-up; --up-axis does not apply")
    try:
        if suffix == ".npy":
            return read_npy(path, up_axis=2 if up_axis is None else up_axis)
        if suffix == ".json":
            return read_json(path)
        if suffix == ".vox":
            return read_vox(path)
        return read_mesh(path, pitch=pitch, up_axis=2 if up_axis is None else up_axis)
    except InvalidInputError as exc:
        message = str(exc)
        raise InvalidStructureError(message if message.startswith(str(path)) else f"{path}: {message}") from None
    except OSError as exc:
        raise InvalidStructureError(f"{path}: cannot read: {_reason(exc)}") from None
    except MemoryError:
        raise InvalidStructureError(f"{path}: too large to read into memory") from None


# ---- numpy ------------------------------------------------------------------
NPY_VERSIONS = ((1, 0), (2, 0), (3, 0))


def read_npy(path: str | os.PathLike, *, up_axis: int = 2) -> Structure:
    """Read a 3-D 0/1 array saved with `numpy.save`.

    The header is checked (version, dtype, shape, size against the file)
    before any data is read; no pickles, no memory beyond the file's size.
    """
    with open(path, "rb") as fh:
        try:
            version = np.lib.format.read_magic(fh)
            if version not in NPY_VERSIONS:
                raise ValueError(f"format version {version[0]}.{version[1]} is not 1.0, 2.0 or 3.0")
            read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                           else np.lib.format.read_array_header_2_0)
            shape, fortran, dtype = read_header(fh)
        except Exception as exc:  # numpy's header parser raises many types for malformed text
            raise InvalidStructureError(f"not a valid .npy file ({_short(str(exc), 120)})") from None
        if len(shape) != 3:
            raise InvalidStructureError(f"expected a 3-D voxel array, got {len(shape)}-D with shape {shape}")
        if any(n < 0 for n in shape):
            raise InvalidStructureError(f"negative dimension in shape {shape}")
        n = int(np.prod(shape, dtype=object))
        if n > MAX_CELLS or max(shape) > MAX_CELLS:  # (0, 2**63, 1) holds no cells but no array has it
            raise InvalidStructureError(
                f"grid of {' x '.join(map(str, shape))} cells exceeds the limit of {MAX_CELLS:,}")
        if dtype.hasobject:
            raise InvalidStructureError("object arrays are not voxel grids (refusing to unpickle)")
        if dtype.kind not in "biuf" or dtype.fields is not None or dtype.subdtype is not None:
            raise InvalidStructureError(f"voxel values must be 0/1 or boolean, got dtype {dtype}")
        nbytes = n * dtype.itemsize
        data = fh.read(nbytes)
    if len(data) < nbytes:
        raise InvalidStructureError(f"array data is truncated: {len(data):,} of {nbytes:,} bytes")
    array = np.frombuffer(data, dtype=dtype, count=n).reshape(shape, order="F" if fortran else "C")
    return Structure.from_array(array, up_axis=up_axis)


def write_npy(structure: Structure, path: str | os.PathLike, *, up_axis: int = 2) -> None:
    """Save the bounding-box grid as a bool .npy whose axis ``up_axis`` points up (default: x, y, z);
    `read_npy` with the same ``up_axis`` reads it back."""
    turn = ((up_axis + 1) % 3, (up_axis + 2) % 3, up_axis)          # what read_npy applies
    with atomic_write(path, "wb") as fh:
        np.save(fh, np.transpose(structure.to_array(), np.argsort(turn)))


# ---- JSON -------------------------------------------------------------------
def structure_to_json(structure: Structure, name: str | None = None) -> dict:
    """The JSON document for ``structure`` (see the module docstring)."""
    doc: dict = {"format": JSON_FORMAT, "version": JSON_VERSION}
    if name:
        doc["name"] = name
    doc["cells"] = [list(c) for c in structure.cells]
    return doc


def structure_from_json(doc: object) -> Structure:
    """Parse a JSON document made by `structure_to_json`."""
    if not isinstance(doc, dict):
        raise InvalidStructureError("JSON structure must be an object with a 'cells' list")
    fmt = doc.get("format", JSON_FORMAT)
    if fmt != JSON_FORMAT:
        raise InvalidStructureError(f"JSON format is {_short(repr(fmt), 60)}, expected {JSON_FORMAT!r}")
    version = doc.get("version", JSON_VERSION)
    if type(version) is not int or version != JSON_VERSION:  # true == 1 and 1.0 == 1 in Python; not here
        raise InvalidStructureError(f"JSON version {_short(repr(version), 40)} is not supported "
                                    f"(expected {JSON_VERSION})")
    cells = doc.get("cells")
    if not isinstance(cells, list):
        raise InvalidStructureError("JSON structure needs a 'cells' list of [x, y, z]")
    for c in cells:
        if not (isinstance(c, list) and len(c) == 3 and all(type(v) is int for v in c)):
            raise InvalidStructureError(f"JSON cell {_short(repr(c), 60)} is not [x, y, z] with integer coordinates")
        if any(abs(v) > MAX_COORDINATE for v in c):
            raise InvalidStructureError(f"JSON cell {_short(repr(c), 60)}: coordinates must be within "
                                        f"+-{MAX_COORDINATE:,}")
    return Structure.from_cells(cells)


def read_json(path: str | os.PathLike) -> Structure:
    """Read our JSON structure format (at most `MAX_JSON_BYTES`)."""
    what = "the structure file"
    return structure_from_json(parse_json_bytes(read_bounded(path, MAX_JSON_BYTES, what), what))


def write_json(structure: Structure, path: str | os.PathLike, name: str | None = None) -> None:
    with atomic_write(path) as fh:
        json.dump(structure_to_json(structure, name), fh)
        fh.write("\n")


# ---- MagicaVoxel .vox ---------------------------------------------------------
def read_vox(path: str | os.PathLike) -> Structure:
    """Read a single-model MagicaVoxel file (z up); colours are ignored.

    The chunk walk only moves forward (every chunk is at least its 12-byte
    header), checks each chunk's sizes against the file before reading it,
    and stops after `MAX_VOX_CHUNKS` chunks.
    """
    data = read_bounded(path, MAX_VOX_BYTES, "MagicaVoxel file")
    if len(data) < 8 or data[:4] != b"VOX ":
        raise InvalidStructureError("not a MagicaVoxel file (missing 'VOX ' header)")
    models: list[np.ndarray] = []
    pos, chunks = 8, 0
    while pos + 12 <= len(data):
        chunks += 1
        if chunks > MAX_VOX_CHUNKS:
            raise InvalidStructureError(f"more than {MAX_VOX_CHUNKS:,} chunks")
        cid, content, children = struct.unpack_from("<4sii", data, pos)
        body = pos + 12
        name = cid.decode("latin-1")
        if content < 0 or children < 0:
            raise InvalidStructureError(f"chunk {name!r} at byte {pos} has a negative size ({content}, {children})")
        if body + content + children > len(data):
            raise InvalidStructureError(f"truncated chunk {name!r} at byte {pos}: its sizes "
                                        f"({content}, {children}) run past the end of the file")
        if cid == b"MAIN":
            pos = body + content  # children follow immediately
            continue
        if cid == b"SIZE":
            if content < 12:
                raise InvalidStructureError(f"SIZE chunk at byte {pos} has {content} bytes, expected 12")
            if min(struct.unpack_from("<3i", data, body)) < 1:
                raise InvalidStructureError(f"SIZE chunk at byte {pos}: model sizes must be positive")
        elif cid == b"XYZI":
            if content < 4:
                raise InvalidStructureError(f"XYZI chunk at byte {pos} has {content} bytes, expected at least 4")
            (n,) = struct.unpack_from("<i", data, body)
            if n < 0 or 4 + 4 * n > content:
                raise InvalidStructureError("XYZI chunk shorter than its voxel count")
            xyzi = np.frombuffer(data, dtype=np.uint8, count=4 * n, offset=body + 4).reshape(n, 4)
            models.append(xyzi[:, :3].astype(np.int64))
        pos = body + content + children
    if not models:
        raise InvalidStructureError("no voxel model (XYZI chunk) found")
    if len(models) > 1:
        raise InvalidStructureError(f"contains {len(models)} models; only single-model files are supported")
    if len(models[0]) == 0:
        raise InvalidStructureError("structure contains no blocks")
    cells = models[0]
    cells = cells - [0, 0, int(cells[:, 2].min())]
    return Structure.from_cells(cells)


def write_vox(structure: Structure, path: str | os.PathLike) -> None:
    """Write a single-model MagicaVoxel file (colour index 1); each axis at most 256 cells."""
    if max(structure.dims) > 256:
        raise InvalidStructureError(f"MagicaVoxel models are at most 256 per axis; dims are {structure.dims}")
    rel = np.asarray(structure.cells) - np.asarray(structure.origin)
    xyzi = np.column_stack([rel, np.ones(len(rel), dtype=np.int64)]).astype(np.uint8).tobytes()
    size = struct.pack("<4sii3i", b"SIZE", 12, 0, *structure.dims)
    voxels = struct.pack("<4sii", b"XYZI", 4 + len(xyzi), 0) + struct.pack("<i", len(rel)) + xyzi
    main = struct.pack("<4sii", b"MAIN", 0, len(size) + len(voxels))
    with atomic_write(path, "wb") as fh:
        fh.write(b"VOX " + struct.pack("<i", 150) + main + size + voxels)


# ---- meshes -----------------------------------------------------------------
def read_mesh(path: str | os.PathLike, *, pitch: float = 1.0, up_axis: int = 2) -> Structure:
    """Voxelize a closed STL/OBJ mesh: a cell is a block when its centre is inside the mesh.

    ``pitch`` is the block side in mesh units; the grid starts at the mesh's
    lower bounding-box corner. Inside tests use trimesh with Embree, one
    layer of centres at a time; at most `MAX_MESH_CELLS` centres.
    """
    _check_pitch(pitch)
    with warnings.catch_warnings(), np.errstate(all="ignore"):  # broken geometry warns on stderr; we say why
        warnings.simplefilter("ignore", RuntimeWarning)
        return _voxelize(path, pitch, up_axis)


def _voxelize(path: str | os.PathLike, pitch: float, up_axis: int) -> Structure:
    import trimesh

    size = os.stat(path).st_size
    if size > MAX_MESH_BYTES:
        raise InvalidStructureError(f"mesh file is larger than the limit of {MAX_MESH_BYTES // 2**20} MiB")
    try:
        mesh = trimesh.load(Path(path), force="mesh")
    except Exception as exc:  # trimesh raises many types for malformed files
        raise InvalidStructureError(f"cannot read mesh ({_short(str(exc), 120)})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InvalidStructureError("mesh has no triangles")
    lo, hi = mesh.bounds
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InvalidStructureError("mesh has vertices that are not finite numbers")
    extent = (hi - lo) / pitch
    if not np.all(np.isfinite(extent)) or float(np.prod(np.maximum(extent, 1.0))) > 2 * MAX_MESH_CELLS:
        raise InvalidStructureError(
            f"pitch {pitch:g} gives a grid of about {' x '.join(f'{e:.3g}' for e in extent)} cells, "
            f"over the limit of {MAX_MESH_CELLS:,}; use a larger --pitch")
    try:
        watertight = mesh.is_watertight
    except Exception:  # degenerate meshes can break trimesh's edge bookkeeping
        watertight = False
    if not watertight:
        raise InvalidStructureError("mesh is not closed (watertight), so its inside is undefined")
    counts = np.maximum(np.ceil(extent - 1e-9), 1).astype(int)
    if int(np.prod(counts, dtype=object)) > MAX_MESH_CELLS:
        raise InvalidStructureError(
            f"pitch {pitch} gives {' x '.join(map(str, counts))} cells, over the limit of {MAX_MESH_CELLS:,}; "
            f"use a larger --pitch")
    axes = [lo[k] + (np.arange(counts[k]) + 0.5) * pitch for k in range(3)]
    xy = np.stack(np.meshgrid(axes[0], axes[1], indexing="ij"), axis=-1).reshape(-1, 2)
    inside = np.zeros(tuple(counts), dtype=bool)
    for k, z in enumerate(axes[2]):
        centres = np.column_stack([xy, np.full(len(xy), z)])
        inside[:, :, k] = np.asarray(mesh.contains(centres), dtype=bool).reshape(counts[0], counts[1])
    if not inside.any():
        raise InvalidStructureError(f"no cell centre falls inside the mesh at pitch {pitch}")
    return Structure.from_array(inside, up_axis=up_axis)
