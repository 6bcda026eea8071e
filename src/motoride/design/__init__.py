"""Designs from exact gradients: sensitivities (:mod:`motoride.design.sensitivities`) and
optimisation (:mod:`motoride.design.optimum`)."""
