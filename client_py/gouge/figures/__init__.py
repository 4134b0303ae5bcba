"""Figures (matplotlib, Agg backend, PNG files): the one place that draws.

``plots`` draws one experiment's quantities (re-exported here); ``loop``
writes all figures of a hysteresis loop; ``sweep`` a sweep folder's and a
comparison's; ``accuracy``, ``delay``, ``models`` and ``shut_in`` the
studies'. No other package imports matplotlib, so the client, the protocols
and the sweep engine run without it (the [analysis] extra brings it).
"""
from gouge.figures.plots import (dilation_before_failure, hysteresis, layer, space_time, state_loops,  # noqa: F401
                                 transients, velocity_vs_pinj)
