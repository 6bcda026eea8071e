"""Models with their parameters set: what the generated modules hold, as numpy arrays.

:mod:`motoride.models.linear` (:class:`LinearModel`, :func:`model`), the records a
model is made of (:mod:`motoride.models.parts`), its parameters
(:mod:`motoride.models.parameters`), where its generated module comes from
(:mod:`motoride.models.loading`) and the derivatives of its matrices
(:mod:`motoride.models.derivatives`).
"""
