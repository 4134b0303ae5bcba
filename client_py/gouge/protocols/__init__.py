"""Experiment protocols: what drives a live client (SPEC §6).

Each protocol runs the simulation in chunks of simulated time and queries
after each, so that its decisions depend only on the simulated state: the
same server state and arguments give the same experiment (sampling, settle).

* ``hysteresis``: the loop's stepping (setups A and B); ``loop`` its
  settings, presets and settling, the sweep protocol ``loop``;
* ``steady_shear``: steady sliding at a list of tau/sigma_n';
* ``shut_in``: raise P_inj until a trigger, shut in, watch for arrest;
* ``controllers``: controllers run in lockstep with the simulation (a
  slip-rate ceiling, a traffic light);
* ``injection_control``: an injection plan under a controller, and a family
  of controllers branching from one shared run;
* ``pressure_step``: a P_inj step on a layer at rest against diffusion;
* ``registry``: the sweep protocols by name. Importing this package imports
  every protocol module below, and each registers itself.

Drive a client with the modules' functions, e.g.
``from gouge.protocols.hysteresis import setup_b``.
"""
# Importing a protocol module registers it; this order is the registry's,
# the order in which a refused sweep spec lists them.
from gouge.protocols import loop, steady_shear, shut_in, injection_control, pressure_step  # noqa: F401
