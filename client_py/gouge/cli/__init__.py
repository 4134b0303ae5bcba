"""The command line (``python -m gouge``), split by topic: ``registry`` (how a
subcommand is declared), ``live`` (verbs that drive a running server),
``shut_in`` (the closed-loop shut-in as one command). ``gouge.__main__``
imports them and builds the parser."""
