"""Figures (matplotlib, Agg backend, PNG files): the one place that draws.

``plots`` draws one experiment's quantities (re-exported here); ``loop``
writes all figures of a hysteresis loop; ``sweep`` a sweep folder's and a
comparison's; ``studies`` those of the study batteries. Nothing below this
package imports matplotlib, so the client and the sweep engine run without it.
"""
from gouge.figures.plots import (dilation_before_failure, hysteresis, layer, space_time, state_loops,  # noqa: F401
                                 transients, velocity_vs_pinj)
