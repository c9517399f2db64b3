"""Malformed input never gives a traceback, a hang, a wrong exit code, two error lines or a stray file.

Three parts, all run against the CLI in-process (Typer's CliRunner), in an
empty working folder that must stay empty:

- hypothesis strategies for each input format (.npy bytes, .json text,
  .vox chunk lists, .stl text and bytes) fed to ``smac check``: exit 0 or 1
  for what parses, 2 with one ``smac: error:`` line for what does not;
- a deterministic corpus of malformed files (`write_corpus`) and argument
  lists (`bad_arguments`), each with the one exit code it must give, and a
  sample of every option given nasty values (`argument_cases`);
- a small sample run as a subprocess, the way a user meets it.

`benchmarks/fuzz_cli.py` runs the corpus and seeded mutations of valid
files, over 1,000 cases, with a per-case timeout, and prints the counts.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from smac_opt.cli import app

runner = CliRunner()
fuzz = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


# ---- running one case and judging it -----------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """An argument list and the exit codes it may give (`{in}` stands for the corpus folder)."""

    args: tuple[str, ...]
    codes: frozenset[int]
    why: str = ""

    def argv(self, inputs: Path) -> list[str]:
        return [a.replace("{in}", str(inputs)) for a in self.args]


def case(*args: str, code: int | tuple[int, ...] = 2, why: str = "") -> Case:
    return Case(tuple(args), frozenset((code,) if isinstance(code, int) else code), why)


def files_under(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def judge(result, codes: frozenset[int], new_files: set[str]) -> list[str]:
    """What is wrong with one CLI run: traceback, exit code, error lines, files left behind."""
    wrong = []
    exc = result.exception
    if (exc is not None and not isinstance(exc, SystemExit)) or "Traceback" in result.output:
        wrong.append(f"traceback: {type(exc).__name__}: {str(exc)[:200]}")
    if result.exit_code not in codes:
        wrong.append(f"exit {result.exit_code}, expected {'/'.join(map(str, sorted(codes)))}")
    if result.exit_code not in (0, 1) or (result.exit_code == 1 and result.stderr.strip()):
        lines = result.stderr.strip().splitlines()
        usage = result.exit_code == 2 and "Usage:" in result.stderr  # Typer's panel for a malformed option
        if not usage and not (len(lines) == 1 and lines[0].startswith("smac: error: ")):
            wrong.append(f"{len(lines)} error lines: {result.stderr[:200]!r}")
    # A refused command leaves nothing behind. Exit 1 with no error line is a run that did not complete;
    # its outputs are whole and documented (a study writes its CSV and figures either way).
    refused = result.exit_code not in (0, 1) or "smac: error:" in result.stderr
    if refused and new_files:
        wrong.append(f"partial output: {sorted(new_files)}")
    return wrong


def run_case(args: list[str], codes: frozenset[int], work: Path) -> list[str]:
    """Run ``smac ARGS`` in-process with ``work`` as the working folder; the problems found."""
    before = files_under(work)
    cwd = os.getcwd()
    os.chdir(work)
    try:
        result = runner.invoke(app, args)
    finally:
        os.chdir(cwd)
    return judge(result, codes, files_under(work) - before)


# ---- the deterministic corpus: malformed files ---------------------------------------------------------

def npy_file(header: str | bytes, body: bytes = b"", version: tuple[int, int] = (1, 0)) -> bytes:
    """A .npy with any header text (lengths as numpy writes them)."""
    text = header.encode("latin-1") if isinstance(header, str) else header
    pad = (-(10 + len(text) + 1)) % 64
    text = text + b" " * pad + b"\n"
    size = struct.pack("<H", len(text)) if version[0] == 1 else struct.pack("<I", len(text))
    return b"\x93NUMPY" + bytes(version) + size + text + body


def npy_array(array: np.ndarray) -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


def vox_file(*chunks: bytes) -> bytes:
    return b"VOX " + struct.pack("<i", 150) + b"".join(chunks)


def chunk(cid: bytes, body: bytes = b"", children: int = 0, content: int | None = None) -> bytes:
    return struct.pack("<4sii", cid, len(body) if content is None else content, children) + body


def stl_ascii(triangles) -> bytes:
    out = ["solid fuzz"]
    for tri in triangles:
        out += ["facet normal 0 0 1", "outer loop", *(f"vertex {x!r} {y!r} {z!r}" for x, y, z in tri),
                "endloop", "endfacet"]
    return ("\n".join(out + ["endsolid fuzz"]) + "\n").encode()


def box_triangles(scale: float = 1.0, corner: float | None = None):
    import trimesh

    box = trimesh.creation.box((1.0, 1.0, 1.0))
    v = box.vertices * scale
    if corner is not None:
        v[0] = corner
    return [tuple(map(tuple, v[f])) for f in box.faces]


F64_MAX = float(np.finfo(np.float64).max)
GOOD_VOX_MODEL = (chunk(b"SIZE", struct.pack("<3i", 2, 2, 2)) +
                  chunk(b"XYZI", struct.pack("<i", 1) + bytes([0, 0, 0, 1])))

MALFORMED: dict[str, bytes] = {
    # .npy: headers numpy's own parser chokes on, sizes that must be refused before allocating
    "token.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (2, 2, 2), '''"),
    "unclosed.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (2, 2, 2"),
    "notdict.npy": npy_file("[1, 2, 3]"),
    "nokeys.npy": npy_file("{'descr': '|b1'}"),
    "huge-shape.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (99999999999999999999, 9, 9), }"),
    "overflow-shape.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (2**64, 2**64, 2**64), }"),
    "zero-by-huge.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (0, 9223372036854775808, 3), }"),
    "negative-shape.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (-1, 2, 2), }"),
    "float-shape.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (2.5, 2, 2), }"),
    "object.npy": npy_file("{'descr': '|O', 'fortran_order': False, 'shape': (1, 1, 1), }", b"\x80\x04N."),
    "huge-item.npy": npy_file("{'descr': '|V2000000000', 'fortran_order': False, 'shape': (1, 1, 1), }"),
    "unicode.npy": npy_file("{'descr': '<U99999999', 'fortran_order': False, 'shape': (1, 1, 1), }"),
    "bad-descr.npy": npy_file("{'descr': 'not a dtype', 'fortran_order': False, 'shape': (1, 1, 1), }"),
    "truncated-data.npy": npy_file("{'descr': '<f8', 'fortran_order': False, 'shape': (4, 4, 4), }", b"\0" * 9),
    "version-9.npy": npy_file("{'descr': '|b1', 'fortran_order': False, 'shape': (1, 1, 1), }", b"\1", (9, 9)),
    "long-header.npy": b"\x93NUMPY\x02\x00" + struct.pack("<I", 2**31) + b"{",
    "magic-only.npy": b"\x93NUMPY",
    "empty.npy": b"",
    "timedelta.npy": npy_array(np.ones((2, 2, 2), dtype="timedelta64[s]")),
    "datetime.npy": npy_array(np.ones((2, 2, 2), dtype="datetime64[D]")),
    "complex.npy": npy_array(np.ones((2, 2, 2), dtype=complex)),
    "structured.npy": npy_array(np.ones((2, 2, 2), dtype=[("a", "<i4")])),
    "strings.npy": npy_array(np.full((2, 2, 2), "1")),
    "twos.npy": npy_array(np.full((2, 2, 2), 2, dtype=np.uint8)),
    "bool-byte-2.npy": npy_array(np.ones((2, 2, 2), dtype=bool)).replace(b"\x01" * 8, b"\x02" * 8),
    "inf.npy": npy_array(np.full((2, 2, 2), np.inf)),
    "zero-size.npy": npy_array(np.zeros((0, 3, 3), dtype=bool)),
    "four-d.npy": npy_array(np.ones((1, 1, 1, 1), dtype=bool)),
    # .json: depth, size and type traps
    "deep-list.json": b"[" * 100_000 + b"]" * 100_000,
    "deep-dict.json": b'{"a":' * 50_000 + b"1" + b"}" * 50_000,
    "digits.json": b'{"cells": [[' + b"9" * 4400 + b", 0, 0]]}",
    "int64-extremes.json": json.dumps({"cells": [[-2**63, 0, 0], [2**63 - 1, 0, 0]]}).encode(),
    "int64-max.json": json.dumps({"cells": [[2**63 - 1, 2**63 - 1, 2**63 - 1]]}).encode(),
    "beyond-uint64.json": json.dumps({"cells": [[2**64, 0, 0]]}).encode(),
    "far-apart.json": json.dumps({"cells": [[0, 0, 0], [10**6, 0, 0]]}).encode(),
    "version-true.json": json.dumps({"version": True, "cells": [[0, 0, 0]]}).encode(),
    "version-float.json": json.dumps({"version": 1.0, "cells": [[0, 0, 0]]}).encode(),
    "version-text.json": json.dumps({"version": "1", "cells": [[0, 0, 0]]}).encode(),
    "format-list.json": json.dumps({"format": [1] * 10_000, "cells": [[0, 0, 0]]}).encode(),
    "bool-cell.json": json.dumps({"cells": [[True, False, False]]}).encode(),
    "float-cell.json": json.dumps({"cells": [[0.0, 0, 0]]}).encode(),
    "nan-cell.json": b'{"cells": [[NaN, 0, 0]]}',
    "infinity-cell.json": b'{"cells": [[Infinity, 0, 0]]}',
    "exp-cell.json": b'{"cells": [[1e400, 0, 0]]}',
    "below-floor.json": json.dumps({"cells": [[0, 0, -1]]}).encode(),
    "no-cells.json": json.dumps({"cells": []}).encode(),
    "cells-dict.json": json.dumps({"cells": {"0": [0, 0, 0]}}).encode(),
    "top-list.json": json.dumps([[0, 0, 0]]).encode(),
    "latin1.json": '{"name": "café", "cells": [[0, 0, 0]]}'.encode("latin-1"),
    "bom.json": b"\xef\xbb\xbf" + json.dumps({"cells": [[0, 0, 0]]}).encode(),
    "nul.json": b"\0" * 64,
    "long-cell.json": json.dumps({"cells": [[[[[[[[0]]]]]]] * 3] * 3}).encode(),
    # .vox: walks that loop, truncations, sizes that lie
    "self-loop.vox": vox_file(chunk(b"MAIN", children=0), chunk(b"LOOP", children=-12)),
    "back-loop.vox": vox_file(chunk(b"MAIN"), chunk(b"XXXX", content=-12)),
    "min-int.vox": vox_file(chunk(b"MAIN"), chunk(b"XXXX", content=-2**31, children=-2**31)),
    "max-int.vox": vox_file(chunk(b"MAIN"), chunk(b"XXXX", content=2**31 - 1, children=2**31 - 1)),
    "main-lies.vox": vox_file(chunk(b"MAIN", children=1000)),
    "short-size.vox": vox_file(chunk(b"MAIN", children=13), chunk(b"SIZE", b"\1")),
    "short-xyzi.vox": vox_file(chunk(b"SIZE", struct.pack("<3i", 2, 2, 2)), chunk(b"XYZI", b"\1\0")),
    "xyzi-count.vox": vox_file(chunk(b"SIZE", struct.pack("<3i", 2, 2, 2)),
                               chunk(b"XYZI", struct.pack("<i", 2**31 - 1))),
    "xyzi-negative.vox": vox_file(chunk(b"SIZE", struct.pack("<3i", 2, 2, 2)), chunk(b"XYZI", struct.pack("<i", -5))),
    "size-zero.vox": vox_file(chunk(b"SIZE", struct.pack("<3i", 0, -1, 2)), chunk(b"XYZI", struct.pack("<i", 0))),
    "no-voxels.vox": vox_file(chunk(b"SIZE", struct.pack("<3i", 2, 2, 2)), chunk(b"XYZI", struct.pack("<i", 0))),
    "two-models.vox": vox_file(GOOD_VOX_MODEL, GOOD_VOX_MODEL),
    "header-only.vox": b"VOX ",
    "many-chunks.vox": vox_file(*[chunk(b"NOTE")] * 70_000),
    "cut-header.vox": vox_file(GOOD_VOX_MODEL)[:-3] + b"",
    # meshes: not-a-number and overflowing geometry, lying binary counts
    "float-max.stl": stl_ascii(box_triangles(corner=F64_MAX)),
    "huge-box.stl": stl_ascii(box_triangles(scale=1e300)),
    "overflow-box.stl": stl_ascii(box_triangles(scale=F64_MAX)),
    "product-overflow.stl": stl_ascii(box_triangles(scale=1e150)),
    "big-box.stl": stl_ascii(box_triangles(scale=1e6)),
    "nan.stl": stl_ascii(box_triangles(corner=float("nan"))),
    "inf.stl": stl_ascii(box_triangles(corner=float("inf"))),
    "open.stl": stl_ascii(box_triangles()[:-1]),
    "binary-lies.stl": b"\0" * 80 + struct.pack("<I", 2**32 - 1) + b"\0" * 50,
    "binary-empty.stl": b"\0" * 80 + struct.pack("<I", 0),
    "ascii-junk.stl": b"solid x\nfacet normal a b c\nendsolid\n",
    "empty.stl": b"",
    "junk.obj": b"v 1 2\nf 1 2 3 4 5\nf 9 9 9\n",
    "nan.obj": b"v nan 0 0\nv 0 nan 0\nv 0 0 nan\nv 1 1 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n",
    # motor catalogs
    "cat-inf.json": b'{"motors": [{"name": "x", "rated_torque_kgcm": 1e999, "mass_kg": 0.06, '
                    b'"speed_s_per_60deg": 0.2, "voltage_V": 6, "source": "me"}]}',
    "cat-infinity.json": b'{"motors": [{"name": "x", "rated_torque_kgcm": Infinity, "mass_kg": 0.06, '
                         b'"speed_s_per_60deg": 0.2, "voltage_V": 6, "source": "me"}]}',
    "cat-text.json": json.dumps({"motors": [{"name": "x", "rated_torque_kgcm": "30", "mass_kg": 0.06,
                                             "speed_s_per_60deg": 0.2, "voltage_V": 6, "source": "me"}]}).encode(),
    "cat-zero-speed.json": json.dumps({"motors": [{"name": "x", "rated_torque_kgcm": 30, "mass_kg": 0.06,
                                                   "speed_s_per_60deg": 0, "voltage_V": 6, "source": "m"}]}).encode(),
    "cat-ints.json": b'{"motors": [1, 2, 3]}',
    "cat-list-name.json": json.dumps({"motors": [{"name": ["x"], "rated_torque_kgcm": 30, "mass_kg": 0.06,
                                                  "speed_s_per_60deg": 0.2, "voltage_V": 6,
                                                  "source": "m"}]}).encode(),
    "cat-binary.json": b"\xff\xfe\0\0garbage",
    "cat-deep.json": b"[" * 100_000,
    "cat-empty.json": b"",
}


def write_corpus(folder: Path) -> Path:
    """Write every `MALFORMED` file, a regular file to put paths under, and a folder named like a file."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in MALFORMED.items():
        (folder / name).write_bytes(data)
    (folder / "regular").write_text("x")
    (folder / "folder.npy").mkdir(exist_ok=True)
    (folder / "folder.json").mkdir(exist_ok=True)
    return folder


# ---- the deterministic corpus: argument lists -------------------------------------------------------

LONG = "a" * 300
NAV = ("navigate", "stairs", "--from", "-1,-1,-1,+z", "--to", "0,0,0,+z")
STUDY = ("study", "scalability", "cube", "--out", "st")


def bad_arguments() -> list[Case]:
    """Argument lists every command must refuse with one line (exit 2) or as infeasible (exit 1)."""
    files = [case("check", f"{{in}}/{name}") for name in MALFORMED if not name.startswith("cat-")
             and name not in ("far-apart.json", "big-box.stl", "bom.json")]
    files += [case("check", "{in}/far-apart.json", code=0, why="a sparse structure within the limits is fine"),
              case("check", "{in}/bom.json", code=0, why="a byte-order mark is allowed"),
              case("check", "{in}/big-box.stl", why="a grid over the mesh limit")]
    catalogs = [case("size-motor", "--starts", "1", "--catalog", f"{{in}}/{name}") for name in MALFORMED
                if name.startswith("cat-")] + [case("size-motor", "--catalog", "{in}/regular/motors.json"),
                                               case("size-motor", "--catalog", "{in}/folder.json")]
    paths = [
        case("check", f"{LONG}.npy"), case("check", f"{LONG}/x.json"), case("check", "{in}/regular/x.npy"),
        case("check", "{in}/folder.npy"), case("check", "{in}/folder.json"), case("check", "/proc/self/mem.npy"),
        case("check", "/proc/self/status"), case("check", "/proc/self/fd/0.json"), case("check", "/dev/null"),
        case("check", "/dev/zero.json"), case("check", "no-such-thing"), case("check", "x" * 5000),
        case("check", "pyramid\nsecond line"), case("check", "file\nname.npy"), case("check", "arch", "--up-axis", "1"),
        case("show", "arch", "--out", f"{LONG}.png"), case("show", "arch", "--out", "{in}/regular/x.png"),
        case("show", "arch", "--out", "."), case("show", "arch", "--out", "{in}/folder.npy"),
        case("show", "arch", "--out", "/proc/x.png"), case("show", "arch", "--out", "/proc/self/x.png"),
        case("show", "arch", "--out", "new/sub/x.gif"), case("show", "arch", "--out", f"new/{LONG}/x.png"),
        case("show", "arch", "--out", "/dev/null"), case("show", "arch", "--out", "/sys/x.svg"),
        case("plan", "cube", "--robots", "2", "--save", "{in}/folder.npy"),
        case("plan", "cube", "--robots", "2", "--save", f"{LONG}.json"),
        case("plan", "cube", "--robots", "2", "--save", "{in}/regular/p.json"),
        case("plan", "cube", "--robots", "2", "--save", "/proc/p.json"),
        case("plan", "cube", "--robots", "2", "--save", "p.json", "--plot", "p.json"),
        case(*NAV, "--out", "{in}/regular/t.json"), case(*NAV, "--out", "."),
        case(*NAV, "--out", "/proc/self/t.json"), case(*NAV, "--plot", f"{LONG}.png"),
        case("study", "scalability", "cube", "--out", "{in}/regular"),
        case("study", "scalability", "cube", "--out", "{in}/regular/sub"),
        case("study", "scalability", "cube", "--out", f"st/{LONG}"),
        case("study", "scalability", "cube", "--out", "/proc/st"),
    ]
    numbers = [
        case("check", "{in}/big-box.stl", "--pitch", "0"), case("check", "pyramid", "--pitch", "0"),
        case("check", "pyramid", "--pitch", "nan"), case("check", "pyramid", "--pitch", "-1"),
        case("check", "pyramid", "--pitch", "inf"), case("check", "pyramid", "--up-axis", "99999999999999999999"),
        case("check", "{in}/twos.npy", "--up-axis", "-1"),
        case("plan", "cube", "--robots", "2", "--time-limit", "-1"),
        case("plan", "cube", "--robots", "2", "--time-limit", "0"),
        case("plan", "cube", "--robots", "2", "--time-limit", "nan"),
        case("plan", "cube", "--robots", "2", "--time-limit", "inf"),
        case("plan", "cube", "--robots", "2", "--time-limit", "1e300"),
        case("plan", "cube", "--robots", "0"), case("plan", "cube", "--robots", "-3"),
        case("plan", "cube", "--robots", "99999999999999999999"),
        case("plan", "cube", "--robots", "2", "--feed", "99999999999999999999,0"),
        case("plan", "cube", "--robots", "2", "--feed", "1,2,3"), case("plan", "cube", "--robots", "2", "--claim", "x"),
        case("plan", "cube", "--robots", "2", "--divisions", "magic"),
        case("plan", "cube", "--robots", "2", "--save", "p.json", "--plot", "plan.bmp",
             why="the plot format is refused before p.json is written"),
        case("plan", "upside-down-l", "--robots", "1", "--save", "p.json", code=1,
             why="unachievable: nothing written"),
        case("check", "hook", "--scaffold", "--scaffold-method", "magic"),
        case("check", "hook", "--scaffold", "--time-limit", "nan"),
        case("plan", "upside-down-l", "--robots", "1", "--scaffold", "--save", "p.json", code=1,
             why="a 1x1 pillar the robot cannot set: refused at plan time, nothing written"),
        case(*NAV, "--weight", "inf"), case(*NAV, "--weight", "nan"), case(*NAV, "--weight", "0.5"),
        case(*NAV, "--weight", "1e9"), case(*NAV, "--engage", "inf"), case(*NAV, "--engage", "-1s"),
        case(*NAV, "--disengage", "1e9 h"), case(*NAV, "--engage", "10**10**10"), case(*NAV, "--engage", "9" * 200),
        case(*NAV, "--cost", "cheap"), case(*NAV, "--planner", "Teleport"),
        case(*NAV, "--out", "t.json", "--plot", "c.bmp", why="the plot format is refused before t.json"),
        case(*NAV, "--out", "t.json", "--plot", "t.json"),
        case("navigate", "stairs", "--from", "-9223372036854775808,-1,-1,+z", "--to", "0,0,0,+z"),
        case("navigate", "stairs", "--from", "99999999999999999999,0,0,+z", "--to", "0,0,0,+z"),
        case("navigate", "stairs", "--from", "0,0,0,+w", "--to", "0,0,0,+z"),
        case("navigate", "stairs", "--from", "0,0", "--to", "0,0,0,+z"),
        case(*STUDY, "--robots", "1-99999999999"), case(*STUDY, "--robots", "99999999999-1"),
        case(*STUDY, "--robots", "1-4,99999999999999999999"), case(*STUDY, "--robots", "0"),
        case(*STUDY, "--robots", "4-1"), case(*STUDY, "--robots", "1,1"), case(*STUDY, "--robots", "1-" * 200),
        case(*STUDY, "--margin", "1000000"), case(*STUDY, "--margin", "-1"), case(*STUDY, "--seeds", "0"),
        case(*STUDY, "--seeds", "99999999999"), case(*STUDY, "--claim", "x"), case(*STUDY, "--timing", "x"),
        case(*STUDY, "--seed", str(2**63 - 1), "--seeds", "2"),
        case("size-links", "--b-over-l", "1e9"), case("size-links", "--a-over-l", "1e9"),
        case("size-links", "--a-over-l", "nan"), case("size-links", "--b-over-l", "-1"),
        case("size-links", "--foot-offset", "1e9"), case("size-links", "--foot-offset", "nan"),
        case("size-links", "--clearance", "100in", code=1, why="a design that cannot move is infeasible"),
        case("size-links", "--clearance", "50", code=1), case("size-links", "--clearance", "0.8", code=1),
        case("size-links", "--clearance", "nan"), case("size-links", "--clearance", "1e400"),
        case("size-links", "--clearance", "3kg"), case("size-links", "--block-side", "1e400m"),
        case("size-links", "--block-side", "10**10**10 m"), case("size-links", "--solve-for", "colour"),
        case("size-links", "--elbow", "sideways"), case("size-links", "--a-datum", "x"),
        case("size-motor", "--acceleration", "0deg/s**2"), case("size-motor", "--acceleration", "-5deg/s**2"),
        case("size-motor", "--acceleration", "nan"), case("size-motor", "--speed", "0deg/s"),
        case("size-motor", "--speed", "inf deg/s"), case("size-motor", "--speed", "1e400deg/s"),
        case("size-motor", "--starts", "99999999999999999999"), case("size-motor", "--starts", "0"),
        case("size-motor", "--starts", "101"), case("size-motor", "--safety-factor", "nan"),
        case("size-motor", "--safety-factor", "0.5"), case("size-motor", "--safety-factor", "inf"),
        case("size-motor", "--b-over-l", "1e9"), case("size-motor", "--b-over-l", "0"),
        case("simulate", "stairs", "--robots", "1", "--faults", "step=nan"),
        case("simulate", "stairs", "--robots", "1", "--faults", "step=1"),
        case("simulate", "stairs", "--robots", "1", "--faults", "loss=inf"),
        case("simulate", "stairs", "--robots", "1", "--faults", "robot=0@nan"),
        case("simulate", "stairs", "--robots", "1", "--faults", "robot=0@inf"),
        case("simulate", "stairs", "--robots", "1", "--faults", "block=0:0:0@1e400"),
        case("simulate", "stairs", "--robots", "1", "--faults", "block=0:0:-5@1"),
        case("simulate", "stairs", "--robots", "1", "--faults", "robot=-1@5"),
        case("simulate", "{in}/self-loop.vox", "--robots", "1"),
        case("simulate", "stairs", "--robots", "1", "--pitch", "nan"),
    ]
    seeds = [case(*cmd, "--seed", seed) for seed in ("-1", str(2**63), str(2**64), "99999999999999999999999")
             for cmd in (("plan", "cube", "--robots", "2"), NAV, STUDY, ("size-motor", "--starts", "1"))]
    usage = [case("plan", "cube", "--robots", "many"), case("check"), case("size-motor", "--starts", "1.5"),
             case("navigate", "stairs"), case("plan", "cube", "--robots", "2", "--seed", "1e3"),
             case("check", "pyramid", "--pitch", "wide"), case("no-such-command")]
    return files + catalogs + paths + numbers + seeds + usage


# Every option of every command, each given each of these values (benchmarks/fuzz_cli.py runs them all).
COMMANDS = {
    "check": (("check", "pyramid"), ("--pitch", "--up-axis")),
    "show": (("show", "arch", "--out", "x.png"), ("--out", "--pitch", "--up-axis")),
    "plan": (("plan", "cube", "--robots", "2"), ("--robots", "--claim", "--feed", "--feeding", "--divisions",
                                                 "--time-limit", "--seed", "--save", "--plot", "--pitch", "--up-axis")),
    "navigate": (NAV, ("--from", "--to", "--planner", "--cost", "--weight", "--engage", "--disengage", "--seed",
                       "--out", "--plot")),
    "size-links": (("size-links",), ("--block-side", "--clearance", "--solve-for", "--a-over-l", "--b-over-l",
                                     "--foot-offset", "--a-datum", "--clearance-datum", "--elbow")),
    "size-motor": (("size-motor", "--starts", "1"), ("--block-side", "--speed", "--acceleration",
                                                     "--safety-factor", "--catalog", "--b-over-l", "--starts",
                                                     "--seed")),
    "study": (("study", "scalability", "tower", "--out", "st", "--robots", "1"),
              ("--robots", "--seeds", "--seed", "--claim", "--feeding", "--feeds", "--timing", "--margin", "--out")),
    "simulate": (("simulate", "tower", "--robots", "1"), ("--faults", "--feeding", "--pitch", "--up-axis")),
}
NASTY = ("nan", "inf", "-inf", "-1", "0", "1e308", "1e-308", "1e400", str(2**63), str(2**64), str(-2**63 - 1),
         "99999999999999999999", "", " ", "abc", "10**10**10", "1-99999999999", ",", "0,0", "1,2,3,4,5",
         "-1,-1,-1,+z", "9223372036854775807,0,0,+z", "\n", LONG, "x.bmp", ".", "/proc/x", "{in}/regular/x",
         "é", "1e9 s", "-5deg/s**2", "0deg/s", "step=0.5,robot=7@1", "block=9:9:9@1", "robot=0@-1")


def argument_cases() -> list[Case]:
    """Each option of each command given each `NASTY` value: exit 0, 1 or 2, never anything else."""
    cases = [case(*base, option, value, code=(0, 1, 2)) for base, options in COMMANDS.values()
             for option in options for value in NASTY]
    cases += [case("check", value, code=(0, 1, 2)) for value in NASTY]
    return cases


# ---- hypothesis strategies, one per format -----------------------------------------------------------

EXTREME_INTS = st.sampled_from([-2**63, 2**63 - 1, 2**63, 2**64, -10**6 - 1, 10**6, 10**6 + 1, 10**30, -10**30])
COORDINATES = st.integers(-3, 3) | EXTREME_INTS
DIMENSION = st.integers(0, 4) | st.sampled_from([-1, 2**31, 2**63, 10**20])
DESCRS = st.sampled_from(["|b1", "|u1", "<i8", ">i2", "<f8", "<f2", "<m8[s]", "<M8[D]", "<c16", "|O", "<U3",
                          "|V8", "|S1", "bogus", ""])


@st.composite
def npy_bytes(draw) -> bytes:
    """A .npy header (well formed or not) and a body of any length."""
    shape = tuple(draw(st.lists(DIMENSION, min_size=0, max_size=4)))
    if draw(st.booleans()):
        header = f"{{'descr': {draw(DESCRS)!r}, 'fortran_order': {draw(st.booleans())}, 'shape': {shape!r}, }}"
    else:
        header = draw(st.text(st.characters(codec="latin-1"), max_size=80))
    if draw(st.booleans()) and header:  # cut or corrupt the header text
        cut = draw(st.integers(0, len(header)))
        header = header[:cut] + draw(st.sampled_from(["", "'''", "(", "\\", "\x00", "}"]))
    version = draw(st.sampled_from([(1, 0), (2, 0), (3, 0), (0, 0), (4, 1)]))
    n = int(np.prod([max(0, min(d, 4)) for d in shape] or [0]))
    body = draw(st.sampled_from([bytes([1]) * n, bytes([0, 1] * n)[:n], b""]) | st.binary(max_size=70))
    data = npy_file(header, body, version)
    if draw(st.booleans()):
        data = data[: draw(st.integers(0, len(data)))]
    return data


JSON_LEAVES = st.none() | st.booleans() | COORDINATES | st.floats() | st.text(max_size=4)
JSON_VALUES = st.recursive(JSON_LEAVES, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=4), inner, max_size=3), max_leaves=12)
CELLS = st.lists(st.lists(COORDINATES, min_size=3, max_size=3) | JSON_VALUES, max_size=5)


@st.composite
def json_text(draw) -> bytes:
    """Structure documents with odd versions, formats and cells; any JSON value; broken text."""
    kind = draw(st.sampled_from(["doc", "value", "broken", "deep"]))
    if kind == "doc":
        doc = {"cells": draw(CELLS | JSON_VALUES)}
        if draw(st.booleans()):
            doc["version"] = draw(st.sampled_from([1, True, 1.0, "1", 2, None, [1]]) | JSON_VALUES)
        if draw(st.booleans()):
            doc["format"] = draw(st.sampled_from(["smac_opt.structure", "other"]) | JSON_VALUES)
        text = json.dumps(doc, allow_nan=True)
    elif kind == "value":
        text = json.dumps(draw(JSON_VALUES), allow_nan=True)
    elif kind == "broken":
        text = json.dumps({"cells": draw(CELLS)}, allow_nan=True)
        cut = draw(st.integers(0, len(text)))
        text = text[:cut] + draw(st.sampled_from(["", "]", "}", ",", "\\", "\ud800", "NaN", "-"]))
    else:
        depth = draw(st.integers(500, 50_000))
        text = "[" * depth + "]" * draw(st.sampled_from([depth, 0, depth - 1]))
    return text.encode("utf-8", "surrogatepass")


VOX_IDS = st.sampled_from([b"MAIN", b"SIZE", b"XYZI", b"PACK", b"RGBA", b"nTRN"]) | st.binary(min_size=4, max_size=4)
CHUNK_SIZE = st.none() | st.sampled_from([-1, -12, -2**31, 0, 4, 12, 2**31 - 1])


@st.composite
def vox_bytes(draw) -> bytes:
    """A chunk list whose declared sizes may lie (negative, huge, pointing back)."""
    chunks = []
    for _ in range(draw(st.integers(0, 5))):
        cid = draw(VOX_IDS)
        if cid == b"SIZE" and draw(st.booleans()):
            body = struct.pack("<3i", *draw(st.lists(st.integers(-2, 4), min_size=3, max_size=3)))
        elif cid == b"XYZI" and draw(st.booleans()):
            voxels = draw(st.lists(st.binary(min_size=4, max_size=4), max_size=6))
            count = draw(st.sampled_from([len(voxels), len(voxels) + 1, -1, 2**31 - 1]))
            body = struct.pack("<i", count) + b"".join(voxels)
        else:
            body = draw(st.binary(max_size=16))
        children = draw(st.sampled_from([0, 0, 0, -12, 12, 2**31 - 1, -2**31]))
        chunks.append(chunk(cid, body, children=children, content=draw(CHUNK_SIZE)))
    data = vox_file(*chunks)
    return data[: draw(st.integers(0, len(data)))] if draw(st.booleans()) else data


FLOATS = st.floats(-10, 10) | st.sampled_from([F64_MAX, -F64_MAX, float("inf"), float("nan"), 1e300, 5e-324, -0.0])


@st.composite
def stl_bytes(draw) -> bytes:
    """ASCII STL boxes with odd scales and corners, random facets, or binary STL whose count lies."""
    kind = draw(st.sampled_from(["box", "facets", "binary"]))
    if kind == "box":
        return stl_ascii(box_triangles(scale=draw(st.sampled_from([1.0, 3.0, 1e-9, 1e6, 1e300, F64_MAX])),
                                       corner=draw(st.none() | FLOATS)))
    if kind == "facets":
        tris = draw(st.lists(st.tuples(*[st.tuples(FLOATS, FLOATS, FLOATS)] * 3), max_size=6))
        return stl_ascii(tris)
    count = draw(st.sampled_from([0, 1, 12, 2**32 - 1]) | st.integers(0, 2**32 - 1))
    return b"\0" * 80 + struct.pack("<I", count) + draw(st.binary(max_size=600))


# ---- the tests -----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    return write_corpus(tmp_path_factory.mktemp("corpus"))


def check_file(tmp_path: Path, name: str, data: bytes, *extra: str) -> None:
    work = tmp_path / "work"
    work.mkdir(exist_ok=True)
    path = tmp_path / name
    path.write_bytes(data)
    wrong = run_case(["check", str(path), *extra], frozenset({0, 1, 2}), work)
    assert not wrong, f"{name} ({len(data)} bytes, {data[:60]!r}...): {wrong}"


@fuzz
@given(data=npy_bytes())
def test_any_npy_bytes_are_read_or_refused_in_one_line(tmp_path, data):
    check_file(tmp_path, "f.npy", data)


@fuzz
@given(data=json_text())
def test_any_json_text_is_read_or_refused_in_one_line(tmp_path, data):
    check_file(tmp_path, "f.json", data)


@fuzz
@given(data=vox_bytes())
def test_any_vox_chunk_list_is_read_or_refused_in_one_line(tmp_path, data):
    check_file(tmp_path, "f.vox", data)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=stl_bytes(), pitch=st.sampled_from(["1", "0.5", "1e-300", "1e300"]))
def test_any_stl_is_read_or_refused_in_one_line(tmp_path, data, pitch):
    check_file(tmp_path, "f.stl", data, "--pitch", pitch)


@pytest.mark.parametrize("c", bad_arguments(), ids=lambda c: " ".join(c.args)[:70])
def test_malformed_input_gives_its_exit_code_in_one_line_and_writes_nothing(corpus, tmp_path, c):
    wrong = run_case(c.argv(corpus), c.codes, tmp_path)
    assert not wrong, f"{c.why}: {wrong}" if c.why else wrong


QUICK_ARGUMENTS = [c for c in argument_cases() if c.args[0] not in ("study", "simulate")][::7]
"""A sample without the options whose valid values start whole simulations (the benchmark runs those)."""


@pytest.mark.parametrize("c", QUICK_ARGUMENTS, ids=lambda c: " ".join(c.args)[:70])
def test_an_option_given_a_nasty_value_exits_0_1_or_2_cleanly(corpus, tmp_path, c):
    wrong = run_case(c.argv(corpus), c.codes, tmp_path)
    assert not wrong, wrong


@pytest.mark.parametrize("name", [n for n in MALFORMED if not n.startswith("cat-")
                                  and n not in ("far-apart.json", "bom.json")])
def test_the_library_refuses_each_malformed_file_with_invalid_structure_error(corpus, name):
    from smac_opt.errors import InvalidStructureError
    from smac_opt.formats import read_structure

    with pytest.raises(InvalidStructureError, match=name.replace(".", r"\.")):
        read_structure(corpus / name)


def test_fault_specs_name_only_robots_and_blocks_the_run_has():
    from smac_opt import structures
    from smac_opt.errors import InvalidInputError
    from smac_opt.sim.faults import Faults

    stairs = structures.stairs()
    ok = Faults.parse("robot=1@600,block=0:0:0@5,block=0:0:-1@9").check(stairs, robots=2, floor=[(0, 0)])
    assert ok.robot_stops == ((1, 600.0),)
    for spec, robots, why in (("robot=2@5", 2, "ids 0 to 1"), ("block=100:100:100@5", 1, "no"),
                              ("block=9:9:-1@5", 1, "neither")):
        with pytest.raises(InvalidInputError, match=why):
            Faults.parse(spec).check(stairs, robots, floor=[(0, 0)])
    for spec in ("step=nan", "step=1", "loss=1.5", "robot=0@nan", "robot=0@inf", "block=0:0:0@1e400",
                 "robot=-1@5", "block=0:0:-2@5", "block=0:0:99999999@5"):
        with pytest.raises(InvalidInputError):
            Faults.parse(spec)


def test_failed_writes_leave_no_folders_behind(tmp_path):
    wrong = run_case(["show", "arch", "--out", f"a/b/{LONG}.png"], frozenset({2}), tmp_path)
    assert not wrong and not list(tmp_path.iterdir())


def test_figure_types_match_what_save_figure_writes():
    from smac_opt.cli.output import FIGURE_TYPES
    from smac_opt.viz.figures import _FORMATS

    assert FIGURE_TYPES == _FORMATS


SUBPROCESS_SAMPLE = [
    case("check", "{in}/token.npy"),
    case("check", "{in}/self-loop.vox"),
    case("plan", "cube", "--robots", "2", "--save", "p.json", "--plot", "plan.bmp"),
    case("size-links", "--clearance", "50", code=1),
]


@pytest.mark.parametrize("c", SUBPROCESS_SAMPLE, ids=lambda c: " ".join(c.args)[:50])
def test_a_sample_as_a_user_runs_it(corpus, tmp_path, c):
    proc = subprocess.run([sys.executable, "-m", "smac_opt", *c.argv(corpus)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode in c.codes, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("smac: error: "), proc.stderr
    assert not list(tmp_path.iterdir())
