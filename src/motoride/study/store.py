"""The Zarr store of a study: one array per metric, one dimension per axis.

Layout (Zarr format 3, readable with ``xarray.open_zarr(STORE)``; its metadata
consolidated in the root):

* a coordinate array per axis (its values, with ``units``), or on a random or
  Latin design the dimension ``design`` and one array per axis along it;
* an array per metric, shape of the design space, chunked as the units of work
  (:func:`motoride.study.work.chunk_shape`), NaN where not yet computed, with
  ``units`` and ``long_name`` (the metric as written); the array is named as the
  metric with ``__`` for each ``:`` (``a_w:rider`` is ``a_w__rider``), a name every
  file system allows, and :func:`load` names it back;
* the root's attributes: the study file's text and its canonical form, its
  fingerprint (the content of the files it names, :mod:`motoride.study.fingerprint`),
  the model, the road and the metrics' units;
* a group ``motoride`` with ``checksum`` (for each unit, a 64-bit BLAKE2b digest
  of each metric's values) and ``done`` (one flag per unit), each unit one chunk
  of both, written after the unit's results: a unit is done when its flag is.

Zarr writes each chunk to a temporary file and renames it into place, so a
process killed at any moment leaves every chunk either old or new: a unit not
flagged is simply computed again.  The skeleton itself is built aside and
renamed into place.  A resumed run trusts nothing it does not check
(:meth:`Store.trusted`): the skeleton's metadata is made again where it is
missing or wrong, and a flagged unit whose chunks cannot be read or whose values
no longer match their checksums is computed again.  A store is resumed only by the
same study: the same canonical form, and the same fingerprint (a model file, a
profile or a parameter file edited since the store was made is refused, naming it).
With ``restart`` a new skeleton is built aside and swapped in for a motoride store
(never for anything else).
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from motoride import budget, files
from motoride.errors import FileError, StudyError, optional_import
from motoride.study.claim import Claim, creating, marked, remove_leftovers
from motoride.study.definition import FORMAT, Study
from motoride.study.fingerprint import changed
from motoride.study.work import Unit, chunk_shape, drawn, regions, unit_count, units

__all__ = [
    "RESTART",
    "Store",
    "checksum",
    "load",
    "replaceable",
    "target_of",
    "variable",
    "verify",
]

MARK = "motoride_study"
"""Root attribute marking a motoride study store (its format version)."""

_FLAGS, _SUMS = "motoride/done", "motoride/checksum"

RESTART = "rerun with --restart to start over, or write to a new store"
"""What to do about a store whose study is not the same any more."""


def _zarr():
    return optional_import("zarr", "a study store", "study")


def checksum(values: np.ndarray) -> int:
    """The 64-bit digest a unit's values of one metric are checked by (never 0)."""
    data = np.ascontiguousarray(values, dtype="<f8").tobytes()
    return int.from_bytes(hashlib.blake2b(data, digest_size=8).digest(), "little") or 1


def variable(metric: str) -> str:
    """The array name of a metric (``peak:tyre_load:front`` -> ``peak__tyre_load__front``)."""
    return metric.replace(":", "__")


def target_of(path: str | os.PathLike) -> Path:
    """Check that ``path`` may be a study store, before any work, creating nothing.

    Raises
    ------
    StudyError
        An empty name, a link, something that is not a folder, or a missing or
        unwritable folder to make it in.
    """
    text = os.fspath(path)
    if not text.strip():
        raise StudyError("--out '' is not allowed: give the path of a store (a folder)")
    target = Path(text)
    if target.is_symlink():
        raise StudyError(f"store {target} is a symbolic link: not written through")
    if target.exists():
        if not target.is_dir():
            raise StudyError(f"store {target} exists and is not a folder: not replaced")
        return target
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise StudyError(f"store {target}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise StudyError(f"store {target}: cannot write in folder {parent}")
    return target


def _not_ours(target: Path) -> StudyError:
    return StudyError(
        f"store {target} exists and is not a motoride study store: not touched (give a new path)"
    )


def replaceable(target: Path) -> None:
    """Check that ``--restart`` may replace ``target``: a real folder whose root says it is
    a motoride study store (of any format), holding nothing at its top but Zarr's root
    metadata and folders (its arrays and groups).

    Raises
    ------
    StudyError
        Naming what is there instead: it is not touched.
    """
    if target.is_symlink() or not target.is_dir() or not marked(target, MARK):
        raise _not_ours(target)
    strays = sorted(
        p.name
        for p in target.iterdir()
        if p.name != "zarr.json" and (p.is_symlink() or not p.is_dir())
    )
    if strays:
        raise StudyError(
            f"store {target} holds {strays[0]!r}, which motoride did not write: not replaced "
            "(move it out, or give a new path)"
        )


class Store:
    """An open study store: :meth:`trusted` units, :meth:`write` one, :meth:`consolidate`."""

    def __init__(self, path: Path, group, study: Study):
        self.path, self.group, self.study = path, group, study
        self.flags = group[_FLAGS]
        self.sums = group[_SUMS]
        self.arrays = {m: group[variable(m)] for m in study.metrics}

    @classmethod
    def open(cls, path: str | os.PathLike, study: Study) -> Store:
        """Open the store of ``study`` at ``path``, made if it does not exist (without
        claiming it: :func:`motoride.study.run` claims the stores it writes).

        Raises
        ------
        StudyError
            If ``path`` is something else, or the store of another study.
        """
        target = target_of(path)
        if not target.exists():
            hold = cls.make(target, study)
            hold.release()
        return cls.existing(target, study)

    @classmethod
    def make(cls, target: Path, study: Study, *, replace: bool = False) -> Claim:
        """Make the store (unless another run just did) and claim it, holding the lock of
        its folder meanwhile; first remove what a killed build of it left there.  With
        ``replace`` a new store is built aside, claimed, and swapped in for the motoride
        store at ``target`` (:func:`replaceable`), which the caller has claimed."""
        parent = target.parent if str(target.parent) else Path(".")
        with creating(parent):
            remove_leftovers(target, MARK)
            if replace and target.exists():
                replaceable(target)
                return _create(target, study, replace=True)
            if not target.exists():
                _create(target, study)
            return Claim(target)

    @classmethod
    def existing(cls, path: str | os.PathLike, study: Study) -> Store:
        """Open the existing store of ``study``, its skeleton checked and made whole."""
        zarr = _zarr()
        target = Path(os.fspath(path))
        try:
            group = zarr.open_group(str(target), mode="r+", use_consolidated=False)
        except Exception:  # not a Zarr hierarchy
            raise _not_ours(target) from None
        made = group.attrs.get(MARK)
        if made is None:
            raise _not_ours(target)
        if made != FORMAT:
            raise StudyError(
                f"store {target} was made in study store format {made}, this motoride writes "
                f"format {FORMAT}: not touched (give a new path)"
            )
        if "fingerprint" not in group.attrs:
            raise StudyError(
                f"store {target} was made by an earlier motoride, which kept no fingerprint "
                f"of the files its numbers depend on: {RESTART}"
            )
        why = changed(group.attrs.get("fingerprint"), study.fingerprint)
        if why is not None:
            raise StudyError(f"store {target}: {why}; {RESTART}")
        if group.attrs.get("canonical") != study.canonical():
            raise StudyError(
                f"store {target} holds another study ({group.attrs.get('source', '?')}): its "
                "results would mix; give a new --out, or rerun the study it was made with"
            )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "not recognized as a component": repaired
            repaired = _repair(group, study)
        if repaired:
            _consolidate(target)
        return cls(target, group, study)

    def trusted(self) -> np.ndarray:
        """One bool per unit: flagged done, and every metric's chunk readable and as
        written (its checksum; a unit of an older store without one: finite values)."""
        done, damaged = _verify(self.group, self.study.metrics, units(self.study))
        for bad in damaged.values():
            done[bad] = False
        return done

    def write(self, unit: Unit, results: dict[str, np.ndarray]) -> None:
        """Write one unit's results, then their checksums, then its flag."""
        for name in self.study.metrics:
            self.arrays[name][unit.region] = results[name]
        self.sums[unit.index] = np.array(
            [checksum(results[name]) for name in self.study.metrics], dtype=np.uint64
        )
        self.flags[unit.index] = 1

    def consolidate(self) -> None:
        """Gather the metadata into the root (what ``xarray.open_zarr`` reads first), unless
        it is there: a unit's writes never change metadata, and a store read only stays so."""
        try:
            root = json.loads((self.path / "zarr.json").read_text())
        except (OSError, ValueError):
            root = {}
        if not root.get("consolidated_metadata"):
            _consolidate(self.path)


def _consolidate(target: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "not part of the Zarr format 3 specification"
        _zarr().consolidate_metadata(str(target))


# ------------------------------------------------------------------- skeleton


def _layout(study: Study) -> list[tuple[str, dict, dict, Callable | None]]:
    """Every array of the skeleton: (name, create_array arguments, attributes, values or
    None); values are a function giving what the array holds from the start."""
    out = []
    if study.design == "grid":
        for axis in study.axes:
            kind = str if isinstance(axis.values[0], str) else "f8"
            out.append(
                (
                    axis.name,
                    {"shape": (axis.size,), "dtype": kind, "dimension_names": [axis.name]},
                    {"units": axis.unit, "section": axis.section},
                    lambda a=axis, k=kind: np.asarray(a.values, dtype=k if k == "f8" else str),
                )
            )
    else:
        out.append(
            (
                "design",
                {"shape": (study.n,), "dtype": "i8", "dimension_names": ["design"]},
                {},
                lambda: np.arange(study.n),
            )
        )
        for axis in study.axes:
            string = isinstance(axis.values[0], str) if axis.values else False
            out.append(
                (
                    axis.name,
                    {
                        "shape": (study.n,),
                        "dtype": str if string else "f8",
                        "dimension_names": ["design"],
                    },
                    {"units": axis.unit, "section": axis.section},
                    lambda a=axis, s=string: drawn(study)[a.name].astype(str if s else "f8"),
                )
            )
    chunks = chunk_shape(study)
    for metric in study.metrics:
        out.append(
            (
                variable(metric),
                {
                    "shape": study.shape,
                    "chunks": chunks,
                    "dtype": "f8",
                    "fill_value": np.nan,
                    "dimension_names": list(study.dims),
                },
                {"units": study.units.get(metric, ""), "long_name": metric},
                None,
            )
        )
    count = unit_count(study)
    out.append(
        (_FLAGS, {"shape": (count,), "chunks": (1,), "dtype": "u1", "fill_value": 0}, {}, None)
    )
    width = len(study.metrics)
    out.append(
        (
            _SUMS,
            {"shape": (count, width), "chunks": (1, width), "dtype": "u8", "fill_value": 0},
            {"metrics": list(study.metrics), "every_unit": True},
            None,
        )
    )
    return out


def _create(target: Path, study: Study, replace: bool = False) -> Claim | None:
    """Build the skeleton aside and rename it into place (:func:`motoride.files.build_folder`);
    with ``replace``, in place of the store there, claiming the new one before the swap
    (the claim, on the folder itself, holds it under its new name: no other run can take
    it between the swap and this one's first write)."""
    zarr = _zarr()
    attributes = {
        MARK: FORMAT,
        "source": study.source,
        "study": study.text,
        "canonical": study.canonical(),
        "fingerprint": study.fingerprint,
        "title": study.title,
        "model": study.model,
        "road": json.dumps({"kind": study.road_kind, **study.road}, default=str),
        "metrics": json.dumps(study.units),
    }

    def build(aside: Path) -> None:
        # The mark is in the root from its first write: a killed build is known as ours.
        group = zarr.open_group(str(aside), mode="w", zarr_format=3, attributes=attributes)
        group.create_group("motoride")
        for name, arguments, attrs, values in _layout(study):
            array = group.create_array(name, **arguments)
            array.attrs.update(attrs)
            if values is not None:
                array[:] = values()
        _consolidate(aside)
        if replace:
            claims.append(Claim(aside))

    claims: list[Claim] = []
    try:
        files.build_folder(target, build, option="store", replace_if=lambda folder: replace)
    except FileError as error:
        for claim in claims:
            claim.release()
        raise StudyError(str(error)) from None
    except BaseException:
        for claim in claims:
            claim.release()
        raise
    if not replace:
        return None
    claims[0].target = target
    return claims[0]


def _repair(group, study: Study) -> bool:
    """Make again each array of the skeleton whose metadata is missing or wrong (a
    metric's chunks are kept, and checked by :func:`_verify`), and rewrite coordinates
    that do not read back as made; whether anything was made again."""
    changed = False
    if "motoride" not in group.group_keys():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            group.create_group("motoride")  # over what it held, which is kept
        changed = True
    for name, arguments, attrs, values in _layout(study):
        try:
            array = group[name]
            ok = tuple(array.shape) == tuple(arguments["shape"]) and tuple(array.chunks) == tuple(
                arguments.get("chunks", array.chunks)
            )
            if ok and name == _SUMS:
                ok = list(array.attrs.get("metrics", [])) == list(study.metrics)
            if ok and values is not None:
                ok = np.array_equal(np.asarray(array[:]).astype(values().dtype), values())
        except Exception:  # noqa: BLE001 - any damage: missing, unreadable, malformed
            ok = False
        if ok:
            continue
        metadata = Path(group.store.root) / name / "zarr.json"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # Missing metadata: made again over the chunks; wrong metadata: made anew.
            array = group.create_array(name, overwrite=metadata.exists(), **arguments)
        array.attrs.update(attrs if name != _SUMS else {**attrs, "every_unit": False})
        if values is not None:
            array[:] = values()
        changed = True
    return changed


# --------------------------------------------------------------- verification


def _rows(array, count: int) -> np.ndarray:
    """An array read whole, else row by row with unreadable rows as zeros."""
    try:
        return np.asarray(array[:])
    except Exception:  # noqa: BLE001 - a damaged chunk: find which
        out = np.zeros(array.shape, dtype=array.dtype)
        for i in range(count):
            try:
                out[i] = array[i]
            except Exception:  # noqa: BLE001
                pass
        return out


def _verify(group, metrics, every: list[Unit]) -> tuple[np.ndarray, dict[str, list[int]]]:
    """(the units flagged done, the done units each metric fails on)."""
    count = len(every)
    done = _rows(group[_FLAGS], count).astype(bool)
    try:
        sums_array = group[_SUMS]
    except KeyError:  # a store of an earlier motoride: finite values are all it can check
        sums, strict, columns = np.zeros((count, len(metrics)), np.uint64), False, list(metrics)
    else:
        sums = _rows(sums_array, count)
        strict = bool(sums_array.attrs.get("every_unit", False))
        columns = list(sums_array.attrs.get("metrics", metrics))
    damaged: dict[str, list[int]] = {}
    if not done.any():
        return done, damaged
    for metric in metrics:
        array = group[variable(metric)]
        j = columns.index(metric) if metric in columns else None
        whole = None
        # Read whole when most units are there (one pass), else unit by unit.
        if 4 * done.sum() >= count and np.prod(array.shape) * 8.0 <= budget.limit() / 4:
            try:
                whole = np.asarray(array[...])
            except Exception:  # noqa: BLE001 - some chunk is damaged: unit by unit
                whole = None
        bad = []
        for unit in every:
            if not done[unit.index]:
                continue
            try:
                values = whole[unit.region] if whole is not None else array[unit.region]
            except Exception:  # noqa: BLE001
                bad.append(unit.index)
                continue
            expected = int(sums[unit.index, j]) if j is not None else 0
            if expected:
                ok = checksum(values) == expected
            else:
                ok = not strict and bool(np.isfinite(values).all())
            if not ok:
                bad.append(unit.index)
        if bad:
            damaged[metric] = bad
    return done, damaged


# ----------------------------------------------------------------------- load


def _damaged(target: Path, metric: str, why: str) -> StudyError:
    return StudyError(
        f"store {target}: variable {metric!r} is damaged ({why}): rerun the sweep that "
        "made it (the same study file and --out) to repair it"
    )


def _opened(path: str | os.PathLike):
    """(target, group, metrics) of a study store, every metric's metadata there."""
    zarr = _zarr()
    target = Path(os.fspath(path))
    if not target.is_dir():
        raise StudyError(f"store {target} does not exist")
    try:
        group = zarr.open_group(str(target), mode="r", use_consolidated=False)
    except Exception:
        raise StudyError(f"store {target} is not a motoride study store") from None
    if group.attrs.get(MARK) != FORMAT:
        raise StudyError(f"store {target} is not a motoride study store")
    try:
        metrics = list(json.loads(group.attrs.get("metrics", "{}")))
    except ValueError:
        raise StudyError(f"store {target} is damaged (its root's metrics)") from None
    arrays = set(group.array_keys())
    for metric in metrics:
        if variable(metric) not in arrays:
            raise _damaged(target, metric, "its metadata is missing")
    return target, group, metrics


def _checked(target: Path, group, metrics: list[str]) -> np.ndarray:
    """The done flags of a store whose every done unit checks out, else one line."""
    try:
        sample = group[variable(metrics[0])]
        every = regions(tuple(sample.shape), tuple(sample.chunks))
        done, damaged = _verify(group, metrics, every)
    except (KeyError, IndexError) as error:
        raise StudyError(f"store {target} is damaged ({error} is missing)") from None
    for metric in metrics:
        if metric in damaged:
            bad = len(damaged[metric])
            raise _damaged(target, metric, f"{bad} of {len(every)} units unreadable or changed")
    return done


def verify(path: str | os.PathLike) -> None:
    """Check every done unit of a study store against its checksums.

    Raises
    ------
    StudyError
        Naming the first damaged variable (a rerun of its sweep repairs it).
    """
    _checked(*_opened(path))


def load(path: str | os.PathLike, *, lazy: bool = False):
    """The study's results as an :class:`xarray.Dataset`, one variable per metric.

    Variables are named by their metrics (``"peak:tyre_load:front"``);
    ``ds.attrs["complete"]`` says whether every unit is done (NaN marks the
    designs not yet computed).  ``ds.to_dataframe()`` is the long table.  Every
    done unit is checked first (:func:`verify`); with ``lazy`` nothing is checked
    or read but the metadata and the coordinates, the values being read as they
    are used.

    Raises
    ------
    StudyError
        For a path that is not a study store, or a damaged store (naming the first
        damaged variable: a rerun of its sweep repairs it).
    """
    xarray = optional_import("xarray", "loading a study store", "study")
    target, group, metrics = _opened(path)
    if lazy:
        done = _rows(group[_FLAGS], group[_FLAGS].shape[0]).astype(bool)
    else:
        done = _checked(target, group, metrics)
    try:
        dataset = xarray.open_zarr(str(target), consolidated=False, chunks=None)
        dataset = dataset.rename({name: name.replace("__", ":") for name in dataset.data_vars})
        if not lazy:
            dataset = dataset.load()
    except Exception as error:  # noqa: BLE001 - a coordinate's damage
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise StudyError(
            f"store {target} is damaged ({reason[:120]}): rerun its sweep to repair it"
        ) from None
    dataset.attrs["complete"] = bool(done.all())
    dataset.attrs["units_done"] = int(done.sum())
    dataset.attrs["units_total"] = int(done.size)
    return dataset
