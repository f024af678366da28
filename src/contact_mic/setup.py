"""contact_mic: Piezo contact-microphone capture node (sounddevice / PortAudio).

Both an ament_python package (colcon) and a plain pip package (``pip install -e``).
"""

from setuptools import find_packages, setup

PACKAGE = "contact_mic"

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
    description="Piezo contact-microphone capture node (sounddevice / PortAudio).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "contact_mic_node = contact_mic.nodes.contact_mic_node:main",
        ],
    },
)
