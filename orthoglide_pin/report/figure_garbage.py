"""The garbage of a figure, freed young: a decorator for the functions that build and save one.

Kept apart from :mod:`orthoglide_pin.report.plots` so that a module can wear it without
importing matplotlib (:mod:`orthoglide_pin.report.accuracy_plot` imports it only when a
picture is drawn).
"""

from __future__ import annotations

import functools
import gc


def freed_young(function):
    """Decorator of a function that builds and saves a figure: the cyclic garbage collector
    is paused while it runs, and one pass over the young generation frees the figure after.

    A figure is 5,000-20,000 objects in reference cycles (each artist knows its figure and
    axes). Built with the collector running, they outlive its young passes while the figure
    is alive and reach the oldest generation, where only a full collection frees them: a
    scan of the whole heap, the machines and models of the report included (two of the
    report's four full collections ran inside figures, 0.13 and 0.16 s CPU here). Paused,
    the figure is still young when it is dropped and one young pass frees it (2-28 ms).
    The collector's state is restored, so nested figure functions are fine.
    """

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            return function(*args, **kwargs)
        finally:
            if was_enabled:
                gc.enable()
            gc.collect(0)

    return wrapper
