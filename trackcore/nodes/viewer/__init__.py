"""The web viewer (`track view`): a page of plain WebGL2 and JavaScript, fed by a WebSocket relay of the bus.

``feed`` subscribes to the bus (latest frame only, per figure), ``outbox`` keeps each
page's unsent messages (latest only, per topic), ``pointer`` turns the page's modifier
drags into ``input/trackball`` events, and ``server`` ties them to an aiohttp app that
also serves ``static/``. Forward kinematics runs in the page (static/kinematics.js).
"""
