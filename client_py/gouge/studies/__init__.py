"""Studies: what is built on the protocols, the analysis, the figures and
the sweep engine to answer a question, each ending in tables and figures.

* ``loop``: one hysteresis loop on a server, start to finish (the demo,
  loop and plot commands);
* ``accuracy``: the speed knobs' price in accuracy, a battery of sweeps;
* ``extremes``: layers and loads at the edges of what is accepted;
* ``delay``: the wet failure delay against diffusion over momentum time;
* ``models``: the fluid models against each other over that ratio;
* ``shut_in``: closed-loop shut-in outcomes over packings;
* ``tables``: the CSV and Markdown cells they share.
"""
