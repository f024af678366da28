# syntax=docker/dockerfile:1
#
# Robot-PC image: Piper CAN driver, contact microphones, cameras, recorder, TCR scorer and the
# `audio-vla` launcher. The project is installed the way `make setup` installs it on a
# workstation: tools/setup.sh with the pins in requirements/*.txt, into /opt/audio-vla/.venv.
#
# Build from the repository root (docker/compose.yaml does this for you):
#   docker build -f docker/robot.Dockerfile -t audio-vla/robot .
# docker/README.md explains the choices below.

ARG ROS_IMAGE=ros:jazzy
FROM ${ROS_IMAGE}

# tools/setup.sh runs python3.11: the ROS wheels pinned in requirements/ros.txt are cp311
# builds, and the base image's own Python is 3.12. uv (pinned in requirements/build.txt)
# installs a standalone CPython of this minor version.
ARG PYTHON_VERSION=3.11
# requirements/ml.txt pins torch==2.13.0. With this extra index pip resolves that pin to its
# CPU build (2.13.0+cpu) instead of PyPI's CUDA build: the robot PC runs no GPU policy.
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu

SHELL ["/bin/bash", "-euo", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONUNBUFFERED=1
WORKDIR /opt/audio-vla

# Debian packages: the project's list (requirements/apt.txt), what setup.sh builds the
# interface package with, and tools for the robot's hardware (candump, ip, arecord, v4l2-ctl).
# With apt.txt installed here, setup.sh's own apt step finds nothing missing.
COPY requirements/apt.txt requirements/apt.txt
# hadolint ignore=DL3008,SC2046
RUN apt-get update; \
    apt-get install -y --no-install-recommends \
        $(grep -v '^#' requirements/apt.txt) \
        cmake g++ make python3-venv \
        can-utils iproute2 alsa-utils v4l-utils; \
    rm -rf /var/lib/apt/lists/*

# CPython 3.11 as /usr/local/bin/python3.11, setup.sh's default interpreter.
COPY requirements/build.txt requirements/build.txt
RUN python3 -m venv /opt/uv-bootstrap; \
    /opt/uv-bootstrap/bin/pip install -q -r requirements/build.txt; \
    if [ ! -x /opt/uv-bootstrap/bin/uv ]; then \
        echo "requirements/build.txt must pin uv: it installs Python 3.11" >&2; \
        exit 1; \
    fi; \
    export UV_PYTHON_INSTALL_DIR=/opt/uv-python UV_MANAGED_PYTHON=1; \
    /opt/uv-bootstrap/bin/uv python install "$PYTHON_VERSION"; \
    ln -s "$(/opt/uv-bootstrap/bin/uv python find "$PYTHON_VERSION")" /usr/local/bin/python3.11; \
    rm -rf /opt/uv-bootstrap /root/.cache; \
    python3.11 -c 'import sys, sysconfig; print(sys.version, sysconfig.get_paths()["include"])'

# The pinned packages in their own layer, so that a change under src/ does not reinstall them:
# the same pip command setup.sh runs, on the same files (tests/docker checks the list).
# setup.sh below runs in full and finds them installed.
COPY requirements/ requirements/
RUN --mount=type=cache,target=/root/.cache/pip \
    python3.11 -m venv .venv; \
    PIP_EXTRA_INDEX_URL="$TORCH_INDEX_URL" .venv/bin/python -m pip install -q \
        -r requirements/ros.txt \
        -r requirements/runtime.txt \
        -r requirements/build.txt \
        -r requirements/test.txt \
        -r requirements/ml.txt \
        -r requirements/sim.txt

# The project itself: `make setup` (include-path fix, audio_vla_msgs build, editable installs,
# executables linked into .venv/bin).
COPY . .
RUN --mount=type=cache,target=/root/.cache/pip \
    PIP_EXTRA_INDEX_URL="$TORCH_INDEX_URL" bash tools/setup.sh; \
    rm -rf build; \
    .venv/bin/python -c 'import rclpy, audio_vla_msgs.msg, torch; print("torch", torch.__version__)'; \
    .venv/bin/audio-vla --help >/dev/null

# The venv is the environment; /opt/ros/jazzy (Python 3.12) is never sourced for the nodes, so
# ros_entrypoint.sh is replaced. Use it explicitly for the ros2 command-line tools.
ENV VIRTUAL_ENV=/opt/audio-vla/.venv \
    PATH=/opt/audio-vla/.venv/bin:${PATH} \
    AUDIO_VLA_WORKSPACE=/opt/audio-vla/ros2_ws
LABEL org.opencontainers.image.title="audio-vla-robot" \
      org.opencontainers.image.description="Audio-VLA node suite for the Piper robot PC"
STOPSIGNAL SIGINT
ENTRYPOINT []
CMD ["audio-vla", "doctor"]
