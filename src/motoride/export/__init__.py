"""Exporting a linear model to other tools: the FMI target (:mod:`motoride.export.fmu`)."""
