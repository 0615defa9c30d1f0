"""The measured data of the reference (Tables 1-3), shipped as package data.

Values are in mm, as printed. :func:`experiment_readings` gives the twelve readings of
experiments 2 and 3 (Table 2) in :data:`~orthoglide_pin.machine.gauges.READINGS` order;
experiment 1 was published only as the six differences ``xy = xy+ - xy-`` (Table 1),
see :func:`experiment_differences`.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

import numpy as np

from ..errors import OrthoglideError
from ..machine.gauges import READINGS

#: The six differences of Table 1, ``<direction><leg>`` = ``+`` reading minus ``-`` reading.
DIFFERENCES = ("xy", "xz", "yx", "yz", "zx", "zy")


@lru_cache(maxsize=1)
def tables() -> dict:
    """The whole data file (mm)."""
    text = resources.files("orthoglide_pin").joinpath("data/paper_tables.json").read_text()
    return json.loads(text)


def difference_matrix() -> np.ndarray:
    """The 6 x 12 matrix turning the twelve readings into :data:`DIFFERENCES`."""
    S = np.zeros((len(DIFFERENCES), len(READINGS)))
    for k, name in enumerate(DIFFERENCES):
        S[k, READINGS.index(name + "+")] = 1.0
        S[k, READINGS.index(name + "-")] = -1.0
    return S


def experiment_readings(experiment: int) -> np.ndarray:
    """Twelve readings [mm] of experiment 2 or 3, in READINGS order."""
    table = tables()["table2"]
    key = str(experiment)
    if key not in table["experiments"]:
        raise OrthoglideError(
            f"the paper gives twelve readings for experiments 2 and 3 only (Table 2), not {experiment}; "
            "experiment 1 has only the six differences of Table 1"
        )
    values = dict(zip(table["rows"], table["experiments"][key]["measured"]))
    return np.array([values[name] for name in READINGS])


def experiment_differences(experiment: int) -> np.ndarray:
    """The six differences [mm] of Table 1 (experiments 1-3), in DIFFERENCES order."""
    table = tables()["table1"]
    key = str(experiment)
    if key not in table["experiments"]:
        raise OrthoglideError(f"the paper has experiments 1, 2 and 3, not {experiment}")
    values = dict(zip(table["columns"], table["experiments"][key]["measured"]))
    return np.array([values[name] for name in DIFFERENCES])
