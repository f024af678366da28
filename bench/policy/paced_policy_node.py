"""policy_node with a stand-in model whose forward takes exactly ``BENCH_FORWARD_S``.

The node is the real one (subscriptions, assembly, worker, publishing); only
``Policy.predict_batch`` is replaced: it waits the forward time, as the CPU does while a GPU
runs the forward, and returns a chunk that holds each observation's joint positions. So the
executed rate is measured at an exact forward time, whatever this machine's model speed.
"""

from __future__ import annotations

import os
import time

import numpy as np

from audio_vla_core.model.policy import Policy
from audio_vla_core.nodes.policy import main

FORWARD_S = float(os.environ["BENCH_FORWARD_S"])


def _stand_in(self: Policy, observations) -> np.ndarray:
    deadline = time.perf_counter() + FORWARD_S
    chunks = np.stack([np.tile(np.asarray(o.proprio, np.float32), (self.config.chunk_size, 1))
                       for o in observations])
    time.sleep(max(0.0, deadline - time.perf_counter()))
    return chunks


Policy.predict_batch = _stand_in

if __name__ == "__main__":
    main()
