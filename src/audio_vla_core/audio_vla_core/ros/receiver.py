"""Serialized subscriptions taken on a thread of their own, in batches.

An rclpy executor does a lot of Python per message: it rebuilds a wait set, makes a task, a
coroutine and a guard-condition round trip for every callback. At a recorder's ~300 messages/s
that is most of its CPU. ``SerializedReceiver`` keeps its subscriptions out of every executor
(their callback group never lets one run them) and serves them from one thread: wait until any
of them has data, let ``batch_period`` pass, then take every waiting message of every
subscription and hand them over as one list. The middleware holds what arrives meanwhile (the
subscriptions' queue depth bounds it), and each message keeps the receive time the middleware
stamped on arrival, so batching changes no timestamp.

The wait set and the take are rclpy's own primitives, the ones its executors and
``rclpy.wait_for_message`` use. Where they are missing (another rclpy), with ``threaded=False``,
or once the thread has failed, the executor runs the subscriptions' ordinary callbacks instead,
one message per hand-over.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any, NamedTuple

from rclpy.callback_groups import CallbackGroup
from rclpy.guard_condition import GuardCondition
from rclpy.node import Node
from rclpy.qos import QoSProfile

log = logging.getLogger(__name__)

_WAIT_NS = 500_000_000  # wake up at least this often to notice a stop


class Received(NamedTuple):
    topic: str
    received_ns: int  # when the middleware received it (the subscriber's clock)
    data: bytes  # CDR
    sent_ns: int  # the publisher's source timestamp


OnBatch = Callable[[list[Received]], None]


class _HandedOver(CallbackGroup):
    """A callback group executors leave alone while ``served`` (its entities are served by the
    receiver's thread) and run like a reentrant group otherwise."""

    def __init__(self) -> None:
        super().__init__()
        self.served = True

    def can_execute(self, entity: Any) -> bool:
        return not self.served

    def beginning_execution(self, entity: Any) -> bool:
        return not self.served

    def ending_execution(self, entity: Any) -> None:
        pass


def _wait_set_api() -> Any | None:
    """rclpy's wait-set binding, or None when this rclpy does not have the one we use."""
    try:
        from rclpy.impl.implementation_singleton import rclpy_implementation as impl

        wait_set = impl.WaitSet
    except (ImportError, AttributeError):
        return None
    needed = ("clear_entities", "add_subscription", "add_guard_condition", "wait")
    return impl if all(hasattr(wait_set, m) for m in needed) else None


class SerializedReceiver:
    """Raw subscriptions of ``node`` whose messages reach ``on_batch`` in lists.

    ``on_batch`` runs on the receiver's thread, or on the executor's in the fallback. Call
    :meth:`close` before the node is destroyed; closing twice is safe.
    """

    def __init__(
        self, node: Node, on_batch: OnBatch, *, batch_period: float = 0.01, threaded: bool = True
    ) -> None:
        self._node = node
        self._on_batch = on_batch
        self._batch_period = batch_period
        self._impl = _wait_set_api() if threaded else None
        self._group = _HandedOver()
        self._group.served = self._impl is not None
        self._subscriptions: list[tuple[Any, str]] = []
        self._stop = threading.Event()
        self._flush_requested = threading.Event()
        self._flushed = threading.Condition()
        self._flushes = 0
        self._thread: threading.Thread | None = None
        self._wake: GuardCondition | None = None
        self.error = ""
        if self._impl is not None:
            self._wake = GuardCondition(None, None, context=node.context)
            self._thread = threading.Thread(target=self._run, name="receiver", daemon=True)
            self._thread.start()

    @property
    def threaded(self) -> bool:
        """True while messages are taken on the receiver's own thread."""
        return self._group.served

    def subscribe(self, msg_type: type, topic: str, qos: QoSProfile) -> None:
        def callback(data: bytes, info: dict) -> None:  # the executor's path
            self._on_batch(
                [Received(topic, info["received_timestamp"], data, info["source_timestamp"])]
            )

        subscription = self._node.create_subscription(
            msg_type, topic, callback, qos, callback_group=self._group, raw=True
        )
        self._subscriptions = [*self._subscriptions, (subscription, topic)]
        if self._wake is not None:
            self._wake.trigger()

    def flush(self, timeout: float = 2.0) -> bool:
        """Hand over everything the middleware has received so far; False after ``timeout``."""
        if not self.threaded:
            return True
        with self._flushed:
            target = self._flushes + 1
            self._flush_requested.set()
            self._wake.trigger()
            return self._flushed.wait_for(
                lambda: self._flushes >= target or not self.threaded, timeout
            )

    def close(self) -> None:
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            self._wake.trigger()
            thread.join(timeout=5.0)
        wake, self._wake = self._wake, None
        if wake is not None and (thread is None or not thread.is_alive()):
            wake.destroy()

    def _run(self) -> None:
        try:
            self._loop()
        except Exception as e:  # noqa: BLE001 - the executor takes over; the owner reports it
            if not self._node.context.ok():
                return  # rclpy shut down under the wait: nothing left to receive
            self.error = f"receiver thread failed ({e!r}); the executor takes the messages"
            log.exception("receiver thread failed")
            self._group.served = False
            with self._flushed:
                self._flushed.notify_all()

    def _loop(self) -> None:
        impl, context = self._impl, self._node.context
        wait_set, size = None, -1
        while not self._stop.is_set():
            subscriptions = self._subscriptions
            if len(subscriptions) != size:
                size = len(subscriptions)
                wait_set = impl.WaitSet(size, 1, 0, 0, 0, 0, context.handle)
            wait_set.clear_entities()
            for subscription, _ in subscriptions:
                wait_set.add_subscription(subscription.handle)
            wait_set.add_guard_condition(self._wake.handle)
            wait_set.wait(_WAIT_NS)
            # Let more arrive, so one wake-up takes many messages (the queues hold them).
            if not self._flush_requested.is_set():
                self._stop.wait(self._batch_period)
            flushing = self._flush_requested.is_set()
            self._flush_requested.clear()
            # Every subscription made before a flush was asked for, even one the wait lacked.
            batch = self._take(self._subscriptions)
            if batch:
                self._on_batch(batch)
            if flushing:
                with self._flushed:
                    self._flushes += 1
                    self._flushed.notify_all()

    @staticmethod
    def _take(subscriptions: list[tuple[Any, str]]) -> list[Received]:
        """Every message waiting in every subscription's queue."""
        batch: list[Received] = []
        append = batch.append
        for subscription, topic in subscriptions:
            handle, msg_type = subscription.handle, subscription.msg_type
            with handle:
                while (taken := handle.take_message(msg_type, True)) is not None:
                    data, info = taken
                    append(
                        Received(topic, info["received_timestamp"], data, info["source_timestamp"])
                    )
        return batch
