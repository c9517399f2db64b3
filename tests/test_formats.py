"""File formats: .npy, JSON, MagicaVoxel .vox, STL/OBJ voxelization; atomic writes."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lattice_strategies import structures

from smac_opt import structures as builtins
from smac_opt.errors import InvalidInputError, InvalidStructureError, UnknownNameError
from smac_opt.formats import (
    atomic_write, load_structure, read_structure, save_structure, write_json, write_npy, write_vox,
)
from smac_opt.lattice import Structure

files = settings(suppress_health_check=[HealthCheck.function_scoped_fixture], max_examples=30)


@files
@given(s=structures())
def test_file_round_trips(tmp_path, s):
    s = s.translated(-s.origin[0], -s.origin[1])
    for suffix, write in ((".npy", write_npy), (".json", write_json), (".vox", write_vox)):
        path = tmp_path / f"s{suffix}"
        write(s, path)
        assert read_structure(path) == s, suffix


@files
@given(s=structures(), up_axis=st.sampled_from([0, 1, 2]))
def test_npy_with_any_up_axis_round_trips(tmp_path, s, up_axis):
    s = s.translated(-s.origin[0], -s.origin[1])
    path = save_structure(s, tmp_path / "s.npy", up_axis=up_axis)
    assert read_structure(path, up_axis=up_axis) == s
    array = np.load(path)
    assert array.shape[up_axis] == s.dims[2]                 # that axis is the height


def test_save_structure_refuses_what_it_cannot_write(tmp_path):
    with pytest.raises(InvalidInputError, match="cannot write '.stl'"):
        save_structure(builtins.arch(), tmp_path / "a.stl")
    with pytest.raises(InvalidInputError, match="always z-up"):
        save_structure(builtins.arch(), tmp_path / "a.json", up_axis=1)
    assert list(tmp_path.iterdir()) == []


def test_load_structure_resolves_names_then_files(tmp_path):
    assert load_structure("pyramid") == builtins.pyramid()
    write_json(builtins.arch(), tmp_path / "a.json", name="arch")
    assert load_structure(tmp_path / "a.json") == builtins.arch()
    assert json.loads((tmp_path / "a.json").read_text())["name"] == "arch"
    with pytest.raises(UnknownNameError):
        load_structure("no-such-thing")


def test_npy_header_is_checked_before_reading_data(tmp_path):
    path = tmp_path / "huge.npy"
    with open(path, "wb") as fh:  # header only: a 2000^3 grid would be 8 GB
        np.lib.format.write_array_header_1_0(
            fh, {"descr": "|b1", "fortran_order": False, "shape": (2000, 2000, 2000)})
    with pytest.raises(InvalidStructureError, match="exceeds the limit of 100,000,000"):
        read_structure(path)


@pytest.mark.parametrize(
    "array, message",
    [
        (np.ones((3, 3)), "3-D"),
        (np.zeros((2, 2, 2)), "no blocks"),
        (np.full((2, 2, 2), 0.5), "0 or 1"),
        (np.array([[[1.0, np.nan]]]), "NaN"),
        (np.array([[["a"]]]), "dtype"),
    ],
)
def test_bad_npy_contents(tmp_path, array, message):
    np.save(tmp_path / "bad.npy", array)
    with pytest.raises(InvalidStructureError, match=message):
        read_structure(tmp_path / "bad.npy")


def test_malformed_files(tmp_path):
    cases = {
        "junk.npy": b"not numpy",
        "junk.json": b"{not json",
        "cells.json": json.dumps({"cells": [[0, 0]]}).encode(),
        "other.json": json.dumps({"format": "else", "cells": []}).encode(),
        "junk.vox": b"RIFF0000",
        "short.vox": b"VOX " + struct.pack("<i", 150) + struct.pack("<4sii", b"MAIN", 0, 100),
        "junk.stl": b"solid nothing\nendsolid\n",
    }
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(InvalidStructureError, match=name):
            read_structure(tmp_path / name)
    with pytest.raises(InvalidStructureError, match="unsupported file type '.txt'"):
        (tmp_path / "a.txt").write_text("x")
        read_structure(tmp_path / "a.txt")
    with pytest.raises(InvalidStructureError, match="no such file"):
        read_structure(tmp_path / "missing.npy")


def test_vox_multi_model_is_refused(tmp_path):
    one = struct.pack("<4sii3i", b"SIZE", 12, 0, 1, 1, 1) + struct.pack("<4siii4B", b"XYZI", 8, 0, 1, 0, 0, 0, 1)
    data = b"VOX " + struct.pack("<i", 150) + struct.pack("<4sii", b"MAIN", 0, 2 * len(one)) + one + one
    (tmp_path / "two.vox").write_bytes(data)
    with pytest.raises(InvalidStructureError, match="2 models"):
        read_structure(tmp_path / "two.vox")


@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_mesh_voxelization_uses_cell_centres(tmp_path, suffix):
    box = trimesh.creation.box((2.0, 1.0, 3.0))  # centred at the origin
    box.export(tmp_path / f"box{suffix}")
    s = read_structure(tmp_path / f"box{suffix}", pitch=0.5)
    assert s.dims == (4, 2, 6) and len(s) == 48
    turned = read_structure(tmp_path / f"box{suffix}", pitch=0.5, up_axis=0)
    assert turned.dims == (2, 6, 4)  # x <- mesh y, y <- mesh z, z <- mesh x


def test_mesh_of_an_l_shape_made_of_two_shells(tmp_path):
    foot = trimesh.creation.box((3.0, 1.0, 1.0))
    foot.apply_translation((1.5, 0.5, 0.5))
    post = trimesh.creation.box((1.0, 1.0, 1.99))  # a hairline gap keeps both shells closed
    post.apply_translation((0.5, 0.5, 2.005))
    trimesh.util.concatenate([foot, post]).export(tmp_path / "l.stl")
    s = read_structure(tmp_path / "l.stl", pitch=1.0)
    assert set(s.cells) == {(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (0, 0, 2)}


def test_open_mesh_and_bad_pitch_are_refused(tmp_path):
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    open_mesh = trimesh.Trimesh(box.vertices, box.faces[:-2])
    open_mesh.export(tmp_path / "open.stl")
    with pytest.raises(InvalidStructureError, match="not closed"):
        read_structure(tmp_path / "open.stl")
    box.export(tmp_path / "box.stl")
    with pytest.raises(InvalidStructureError, match="pitch must be a positive"):
        read_structure(tmp_path / "box.stl", pitch=0.0)
    with pytest.raises(InvalidStructureError, match="over the limit"):
        read_structure(tmp_path / "box.stl", pitch=1e-3)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as fh:
            fh.write("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_write_vox_refuses_models_over_256():
    with pytest.raises(InvalidStructureError, match="256"):
        write_vox(Structure.from_cells([(0, 0, 0), (300, 0, 0)]), "/nonexistent/x.vox")
