"""``python -m piper_driver.sim`` is ``piper-sim``."""
from piper_driver.sim.cli import main

main()
