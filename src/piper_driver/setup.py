"""piper_driver: AgileX Piper CAN driver, chunk executor, teleop observer and simulator.

Both an ament_python package (colcon) and a plain pip package (``pip install -e``).
"""

from setuptools import find_packages, setup

PACKAGE = "piper_driver"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    python_requires=">=3.10",
    zip_safe=False,
    description="AgileX Piper CAN driver, chunk executor, teleop observer and simulator.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "piper_driver_node = piper_driver.nodes.driver_node:main",
            "piper-sim = piper_driver.sim.cli:main",
        ],
    },
)
