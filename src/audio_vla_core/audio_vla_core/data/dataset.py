"""Map-style dataset over indexed episodes: global index -> (episode, step) -> Sample.

Plain Python (no torch import), usable directly by ``torch.utils.data.DataLoader``. Bag
handles open lazily in whichever process reads, so workers forked by a DataLoader each get
their own.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence

import cv2
import numpy as np

from audio_vla_core.data.alignment import chunk_rows
from audio_vla_core.data.augment import ImageAugment
from audio_vla_core.data.image import resize_square
from audio_vla_core.data.index import EpisodeIndex
from audio_vla_core.data.reader import EpisodeReader
from audio_vla_core.data.sample import Sample
from audio_vla_core.data.spec import DatasetSpec


def init_worker(worker_id: int) -> None:
    """``worker_init_fn`` for DataLoader workers: one OpenCV thread each, since the workers
    are the parallelism (more threads per worker only contend for the same cores)."""
    cv2.setNumThreads(1)


class EpisodeDataset:
    """Every step of ``episodes`` as a :class:`Sample`, in episode order.

    ``augment`` (training only) transforms each camera frame with a generator seeded by
    ``(seed, epoch, index)``; :meth:`set_epoch` before each epoch's loader gives fresh draws.
    At most ``open_episodes`` bags are open per process, each keeping ``cache_chunks``
    decoded chunks, which bounds memory however many episodes there are (4 x 4 x 4 MiB
    chunks by default).
    """

    def __init__(self, episodes: Sequence[EpisodeIndex], spec: DatasetSpec, *,
                 augment: ImageAugment | None = None, seed: int = 0,
                 cache_chunks: int = 4, open_episodes: int = 4) -> None:
        self.episodes = list(episodes)
        self.spec = spec
        self.augment = augment
        self.seed = seed
        self.epoch = 0
        self.cache_chunks = cache_chunks
        self.open_episodes = open_episodes
        self._ends = np.cumsum([e.steps for e in self.episodes], dtype=np.int64)
        self._readers: OrderedDict[int, EpisodeReader] = OrderedDict()

    def __len__(self) -> int:
        return int(self._ends[-1]) if len(self._ends) else 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def locate(self, index: int) -> tuple[int, int]:
        """``(episode number, step)`` of a global sample index."""
        if not 0 <= index < len(self):
            raise IndexError(f"sample {index} out of range for {len(self)} samples")
        episode = int(np.searchsorted(self._ends, index, side="right"))
        start = int(self._ends[episode - 1]) if episode else 0
        return episode, index - start

    def reader(self, episode: int) -> EpisodeReader:
        """The open reader of an episode; the least recently used one closes beyond the cap."""
        reader = self._readers.get(episode)
        if reader is not None:
            self._readers.move_to_end(episode)
            return reader
        reader = self._readers[episode] = EpisodeReader(self.episodes[episode], self.spec,
                                                        self.cache_chunks)
        if len(self._readers) > self.open_episodes:
            self._readers.popitem(last=False)[1].close()
        return reader

    def close(self) -> None:
        for reader in self._readers.values():
            reader.close()
        self._readers.clear()

    def __getstate__(self) -> dict:
        """Pickled to worker processes without open readers."""
        return {**self.__dict__, "_readers": OrderedDict()}

    def __getitem__(self, index: int) -> Sample:
        episode_no, step = self.locate(int(index))
        episode = self.episodes[episode_no]
        reader = self.reader(episode_no)
        rng = (np.random.default_rng([self.seed, self.epoch, int(index)])
               if self.augment else None)
        images = {}
        for camera in self.spec.cameras:
            image = reader.image(camera, step)
            if self.spec.image_size is not None:
                image = resize_square(image, self.spec.image_size)
            images[camera] = self.augment(image, rng) if rng is not None else image
        audio, missing = reader.audio(step)
        rows, mask = chunk_rows(step, episode.steps, self.spec.chunk_size)
        return Sample(
            images=images,
            audio=audio,
            audio_missing=missing,
            proprio=episode.proprio[step],
            actions=episode.actions[rows],
            action_mask=mask,
            instruction=episode.instruction,
            episode_id=episode.episode_id,
            step=step,
            time_ns=episode.step_time(step),
        )
