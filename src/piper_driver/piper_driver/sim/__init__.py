"""piper-sim: the Piper emulated at the CAN level (frames in, feedback frames out).

``SimulatedPiper`` is the arm; ``SimRunner`` drives it over a link: a python-can bus
(``CanBusLink``, e.g. the in-process ``virtual`` interface) or a pseudo-terminal speaking SLCAN
(``SlcanServer``), which any unmodified python-can ``slcan`` client can open.
"""
