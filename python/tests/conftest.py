"""Shared by the Python module's tests: where the bundled data and the stance-iaa command are, and a
tiny reader of the storage files (.sto) the command writes, independent of the module."""
import os
import pathlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = pathlib.Path(os.environ.get("STANCE_DATA", ROOT / "data"))
RUNNING = DATA / "running_hamner2010_subject02_iaa"


def read_sto(path):
    """(labels without 'time', times (rows,), values (rows, columns)) of an OpenSim storage file."""
    lines = pathlib.Path(path).read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    labels = lines[end + 1].split("\t")
    rows = [line.split() for line in lines[end + 2:] if line.strip()]
    table = np.array(rows, dtype=float).reshape(len(rows), len(labels))
    assert labels[0] == "time", path
    return labels[1:], table[:, 0], table[:, 1:]


def data_lines(path):
    """The rows of a storage file as printed (the text after 'endheader' and the labels)."""
    lines = pathlib.Path(path).read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    return lines[end + 1:]


@pytest.fixture(scope="session")
def stance_iaa():
    """The stance-iaa executable of this build (ctest sets STANCE_IAA); its outputs are the reference."""
    path = os.environ.get("STANCE_IAA")
    if not path:
        pytest.fail("STANCE_IAA is not set: run these tests through ctest (python_tests), or set it to stance-iaa")
    assert pathlib.Path(path).is_file(), path
    return path


@pytest.fixture(scope="session")
def stance_compare():
    """The stance-compare executable of this build (ctest sets STANCE_COMPARE); its tables are the reference."""
    path = os.environ.get("STANCE_COMPARE")
    if not path:
        pytest.fail("STANCE_COMPARE is not set: run these tests through ctest (python_tests), or set it to stance-compare")
    assert pathlib.Path(path).is_file(), path
    return path
