"""audio_vla_sim: the MuJoCo workcell (Piper on emulated CAN, cameras, contact audio, scale).

Both an ament_python package (colcon) and a plain pip package (``pip install -e``).
"""

from setuptools import find_packages, setup

PACKAGE = "audio_vla_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["sounds/*.wav", "sounds/index.csv"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    python_requires=">=3.10",
    zip_safe=False,
    description="MuJoCo workcell: Piper on emulated CAN, cameras, contact audio, scale.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_node = audio_vla_sim.nodes.sim_node:main",
        ],
    },
)
