"""Design studies: many designs of one model on one road, streamed into a Zarr store::

    from motoride import study
    spec = study.read("examples/castor_study.toml")
    study.run(spec, "castor.zarr")
    ds = study.load("castor.zarr")              # an xarray.Dataset

:func:`read` checks a study file (:mod:`motoride.study.definition`); :func:`run`
computes the units of work the store lacks, in this process, in local
processes or on a Dask cluster (:mod:`motoride.study.runner`), each unit's
metrics streamed without histories; :func:`load` opens the store as an
``xarray.Dataset`` (:mod:`motoride.study.store`).  A store is resumed only by the
same study, made from the same files (its fingerprint,
:mod:`motoride.study.fingerprint`); ``run(spec, store, restart=True)`` starts over.
The store needs the ``study`` extra (xarray, zarr, tqdm), a cluster the ``dask`` extra.
"""

from motoride.errors import StudyError
from motoride.study.definition import Axis, Study, parse, read
from motoride.study.runner import Summary, run
from motoride.study.store import load

__all__ = ["Axis", "Study", "StudyError", "Summary", "load", "parse", "read", "run"]
