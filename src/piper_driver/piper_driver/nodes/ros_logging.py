"""Forward the plain modules' ``logging`` records to a node's ROS logger."""
from __future__ import annotations

import logging

from rclpy.node import Node


class RosLogHandler(logging.Handler):
    def __init__(self, node: Node) -> None:
        super().__init__()
        self._logger = node.get_logger()

    def emit(self, record: logging.LogRecord) -> None:
        message = f"[{record.name}] {record.getMessage()}"
        if record.levelno >= logging.ERROR:
            self._logger.error(message)
        elif record.levelno >= logging.WARNING:
            self._logger.warning(message)
        elif record.levelno >= logging.INFO:
            self._logger.info(message)
        else:
            self._logger.debug(message)


def forward_logs(node: Node, package: str) -> RosLogHandler:
    """Attach (once per node) a handler for ``package``'s loggers; returns it for removal."""
    handler = RosLogHandler(node)
    logger = logging.getLogger(package)
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    logger.propagate = False
    return handler
