"""Base of every device-like resource (audio and camera sources): open, close, and a context
manager around them. ``close()`` must be safe to call twice."""

from __future__ import annotations

import abc
from typing import Self


class Resource(abc.ABC):
    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @abc.abstractmethod
    def open(self) -> None: ...

    @abc.abstractmethod
    def close(self) -> None: ...
