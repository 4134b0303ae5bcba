"""Analysis of Gouge experiments: pure functions on numpy arrays, step
records and run files; nothing here talks to a server.

Units are Gouge's nondimensional ones (SPEC §1): length d̄ (mean grain
diameter), mass m̄ = rho_s·pi·d̄³/6, stress E (grain Young's modulus), time
t0 = sqrt(m̄/(E·d̄)). Hence velocity is in d̄/t0, shear rate in 1/t0, the
strengthening coefficient lambda in t0, and the grain density is
rho_s = 6/pi m̄/d̄³.

* ``fits``: steady state, mu_static/mu_kinetic, rate strengthening,
  transients and lambda (re-exported here, with ``slip_events``);
* ``slip_events``: slip events and the failure delay of a velocity series;
* ``windows``: window means, the first quiet window, sustained sliding;
* ``loop``: a hysteresis loop's numbers (its results.json) and scalars;
* ``diffusion``: the pressure step against 1D diffusion and consolidation;
* ``run_file``: reading a run file back; ``contacts``: a snapshot's contacts;
* ``stats``: mean ± standard error over an ensemble, numbers from JSON.

scipy is imported only by the fits that need it (the [analysis] extra).
"""
from gouge.analysis.fits import (RHO_S, HysteresisAmplitude, LambdaComparison, RateStrengtheningFit,  # noqa: F401
                                 SteadyState, TransientFit, compare_lambda, cycles_of, fit_branch3,
                                 fit_rate_strengthening, fit_transient, hysteresis_amplitude, lambda_from_zeta,
                                 loop_state, mu_kinetic, mu_static, shear_rate_of, solid_fraction, steady_state,
                                 zeta_from_lambda)
from gouge.analysis.slip_events import EventCatalogue, FailureDelay, SlipEvent, failure_delay, slip_events  # noqa: F401
from gouge.analysis.windows import window_mean_velocity  # noqa: F401
