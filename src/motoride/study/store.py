"""The Zarr store of a study: one array per metric, one dimension per axis.

Layout (Zarr format 3, readable with ``xarray.open_zarr(STORE)``):

* a coordinate array per axis (its values, with ``units``), or on a random or
  Latin design the dimension ``design`` and one array per axis along it;
* an array per metric, shape of the design space, chunked as the units of work
  (:func:`motoride.study.work.chunk_shape`), NaN where not yet computed, with
  ``units`` and ``long_name``;
* the root's attributes: the study file's text and its canonical form, the
  model, the road and the metrics' units;
* a group ``motoride`` with ``done`` (one flag per unit, one chunk each),
  written after the unit's results: a unit is done exactly when its flag is.

Zarr writes each chunk to a temporary file and renames it into place, so a
process killed at any moment leaves every chunk either old or new: a unit not
flagged is simply computed again.  The skeleton itself is built aside and
renamed into place.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from motoride import files
from motoride.errors import FileError, StudyError, optional_import
from motoride.study.definition import FORMAT, Study
from motoride.study.work import Unit, chunk_shape, units

__all__ = ["Store", "load"]

MARK = "motoride_study"
"""Root attribute marking a motoride study store (its format version)."""


def _zarr():
    return optional_import("zarr", "a study store", "study")


class Store:
    """An open study store: :meth:`missing` units, :meth:`write` one, :meth:`done`."""

    def __init__(self, path: Path, group):
        self.path, self.group = path, group
        self.flags = group["motoride/done"]

    @classmethod
    def open(cls, path: str | os.PathLike, study: Study) -> Store:
        """Open the store of ``study`` at ``path``, made if it does not exist.

        Raises
        ------
        StudyError
            If ``path`` is something else, or the store of another study.
        """
        zarr = _zarr()
        target = Path(os.fspath(path))
        if not os.fspath(path).strip():
            raise StudyError("--out '' is not allowed: give the path of a store (a folder)")
        if target.is_symlink():
            raise StudyError(f"store {target} is a symbolic link: not written through")
        if not target.exists():
            _create(target, study)
        elif not target.is_dir():
            raise StudyError(f"store {target} exists and is not a folder: not replaced")
        try:
            group = zarr.open_group(str(target), mode="r+")
        except Exception:  # not a Zarr hierarchy
            raise StudyError(
                f"store {target} exists and is not a motoride study store: not touched "
                "(give a new path)"
            ) from None
        made = group.attrs.get(MARK)
        if made is None:
            raise StudyError(
                f"store {target} exists and is not a motoride study store: not touched "
                "(give a new path)"
            )
        if made != FORMAT:
            raise StudyError(
                f"store {target} was made in study store format {made}, this motoride writes "
                f"format {FORMAT}: not touched (give a new path)"
            )
        if group.attrs.get("canonical") != study.canonical():
            raise StudyError(
                f"store {target} holds another study ({group.attrs.get('source', '?')}): its "
                "results would mix; give a new --out, or rerun the study it was made with"
            )
        return cls(target, group)

    def done(self) -> np.ndarray:
        """One bool per unit: computed and written."""
        return np.asarray(self.flags[:], dtype=bool)

    def write(self, unit: Unit, results: dict[str, np.ndarray]) -> None:
        """Write one unit's results, then its flag."""
        for name, values in results.items():
            self.group[_variable(name)][unit.region] = values
        self.flags[unit.index] = 1


def _variable(metric: str) -> str:
    """The array name of a metric (``peak:tyre_load:front`` -> ``peak__tyre_load__front``)."""
    return metric.replace(":", "__")


def _create(target: Path, study: Study) -> None:
    """Build the skeleton aside and rename it into place (:func:`motoride.files.build_folder`)."""
    zarr = _zarr()
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise StudyError(f"store {target}: the folder {parent} does not exist")

    def build(aside: Path) -> None:
        group = zarr.open_group(str(aside), mode="w", zarr_format=3)
        group.attrs.update(
            {
                MARK: FORMAT,
                "source": study.source,
                "study": study.text,
                "canonical": study.canonical(),
                "title": study.title,
                "model": study.model,
                "road": json.dumps({"kind": study.road_kind, **study.road}, default=str),
                "metrics": json.dumps(study.units),
            }
        )
        dims = study.dims
        if study.design == "grid":
            for axis in study.axes:
                kind = str if isinstance(axis.values[0], str) else "f8"
                coordinate = group.create_array(
                    axis.name, shape=(axis.size,), dtype=kind, dimension_names=[axis.name]
                )
                coordinate[:] = np.asarray(axis.values, dtype=kind if kind == "f8" else str)
                coordinate.attrs.update({"units": axis.unit, "section": axis.section})
        else:
            design = group.create_array(
                "design", shape=(study.n,), dtype="i8", dimension_names=["design"]
            )
            design[:] = np.arange(study.n)
            for name, values in study.samples().items():
                axis = next(a for a in study.axes if a.name == name)
                kind = "f8" if values.dtype.kind == "f" else str
                array = group.create_array(
                    name, shape=(study.n,), dtype=kind, dimension_names=["design"]
                )
                array[:] = values.astype(kind if kind == "f8" else str)
                array.attrs.update({"units": axis.unit, "section": axis.section})
        chunks = chunk_shape(study)
        for metric in study.metrics:
            array = group.create_array(
                _variable(metric),
                shape=study.shape,
                chunks=chunks,
                dtype="f8",
                fill_value=np.nan,
                dimension_names=list(dims),
            )
            array.attrs.update({"units": study.units.get(metric, ""), "long_name": metric})
        count = len(units(study))
        sub = group.create_group("motoride")
        sub.create_array("done", shape=(count,), chunks=(1,), dtype="u1", fill_value=0)

    try:
        files.build_folder(target, build, option="store")
    except FileError as error:
        raise StudyError(str(error)) from None


def load(path: str | os.PathLike):
    """The study's results as an :class:`xarray.Dataset`, one variable per metric.

    Variables are named by their metrics (``"peak:tyre_load:front"``);
    ``ds.attrs["complete"]`` says whether every unit is done (NaN marks the
    designs not yet computed).  ``ds.to_dataframe()`` is the long table.
    """
    xarray = optional_import("xarray", "loading a study store", "study")
    zarr = _zarr()
    target = Path(os.fspath(path))
    if not target.is_dir():
        raise StudyError(f"store {target} does not exist")
    try:
        group = zarr.open_group(str(target), mode="r")
    except Exception:
        raise StudyError(f"store {target} is not a motoride study store") from None
    if group.attrs.get(MARK) != FORMAT:
        raise StudyError(f"store {target} is not a motoride study store")
    done = np.asarray(group["motoride/done"][:], dtype=bool)
    dataset = xarray.open_zarr(str(target), consolidated=False)
    dataset = dataset.rename({name: name.replace("__", ":") for name in dataset.data_vars})
    dataset = dataset.load()
    dataset.attrs["complete"] = bool(done.all())
    dataset.attrs["units_done"] = int(done.sum())
    dataset.attrs["units_total"] = int(done.size)
    return dataset
