"""Plots drawn from saved outputs.  matplotlib is imported inside each function (Agg backend);
every function returns a Figure and never calls ``plt.show()``.

Modules: ``convergence`` (curves against evaluations, box plots), ``path2d``, ``path3d``, ``tours``.
"""
