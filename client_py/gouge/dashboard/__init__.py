"""The browser view: a thin client of the same protocol as every other.

``python -m gouge dashboard`` runs a small web server on 127.0.0.1 (aiohttp)
that subscribes to the server's PUB socket, forwards frames and events to the
page over a WebSocket at most ``UPDATES_PER_SECOND`` times a second, and
turns the page's controls into ordinary commands through a Client. It never
touches the World any other way. ``bridge`` is the protocol side, ``outbox``
each page's bounded queue, ``web`` the HTTP side (Origin check against
``origins``, token, static page, the ``headers`` of every response); the
command is gouge.cli.dashboard.
"""
