"""The studio (`track studio`): an interactive track editor in the browser, over the core tools.

``session`` holds the open motion and its ``history`` (immutable sequences), ``operations``
checks the page's requests and applies them with the core tools (``scoped`` runs an edit on
the tracks it concerns only), ``protocol`` frames the messages, ``server`` serves the page
(``static/``, with the viewer's drawing modules) and ``live`` makes the studio a bus node.
"""
