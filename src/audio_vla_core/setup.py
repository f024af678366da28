"""audio_vla_core: model, data, policy, recorder, TCR, replay, camera node and the `audio-vla` CLI.

Both an ament_python package (colcon) and a plain pip package (``pip install -e``).
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "audio_vla_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["config/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob(f"{PACKAGE}/config/*.xml")),
    ],
    python_requires=">=3.10",
    zip_safe=False,
    description="Audio-VLA policy, data, recording, scoring and launcher",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "audio-vla = audio_vla_core.cli.main:main",
            "camera_node = audio_vla_core.nodes.camera:main",
            "recorder_node = audio_vla_core.nodes.recorder:main",
            "policy_node = audio_vla_core.nodes.policy:main",
            "scale_node = audio_vla_core.nodes.scale:main",
            "tcr_node = audio_vla_core.nodes.tcr:main",
            "signal_generator_node = audio_vla_core.nodes.signal_generator:main",
            "topic_monitor_node = audio_vla_core.nodes.topic_monitor:main",
            "run_summary_node = audio_vla_core.nodes.run_summary:main",
        ],
    },
)
