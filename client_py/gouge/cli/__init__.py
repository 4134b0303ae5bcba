"""The command line (``python -m gouge``), one module per topic: ``registry``
(how a subcommand is declared), ``live`` (verbs that drive a running server),
``shut_in`` (the closed-loop shut-in as one command), ``dashboard`` (the
browser view), ``keygen``, ``loop`` (demo, loop, plot), ``sweep``,
``studies`` (accuracy and the study tables); ``main`` imports them all and
builds the parser."""
