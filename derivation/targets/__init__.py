"""Code-generation targets besides the numpy module: C and MATLAB/Octave, on one base.

Each target is a small generator (:mod:`.c`, :mod:`.matlab`) over :mod:`.base`, which
derives the model once (:func:`motoride.derivation.emit.derive_parts`), splits every
matrix into shared subexpressions and entries exactly as the numpy module does
(:func:`motoride.derivation.emit.common_subexpressions`), and renders the target's
templates in ``derivation/templates/``.  :func:`generate` gives a target's files as
texts; :func:`motoride.derivation.codegen.derive_file` writes them.  Linear models
only: a model file's energies must give ``M q'' + C q' + K q = K_u u + C_u u'``.
"""

from .base import Source, Target, TargetError, source_of
from .c import C
from .matlab import Matlab

TARGETS: dict[str, Target] = {"c": C(), "matlab": Matlab()}
"""Every target by the name ``motoride export --to`` gives it."""

__all__ = ["TARGETS", "Source", "Target", "TargetError", "generate", "source_of"]


def generate(target: str, model, source_name: str, source: bytes) -> dict[str, str]:
    """The files of ``target`` for ``model``: file name -> text.

    Raises
    ------
    TargetError
        For an unknown target, or a model the target cannot name (a parameter or
        model name that is a keyword of the target language).
    """
    if target not in TARGETS:
        raise TargetError(f"unknown target {target!r}: allowed are {', '.join(TARGETS)}")
    chosen = TARGETS[target]
    return chosen.files(source_of(model, source_name, source, chosen))
