"""On-disk cache of contaminated datasets, keyed by every value they depend on.

Jobs of the same (regime, seed) share one file. The key is a hash of the
generating config plus the source of the code that generates it, so editing
the simulator or an injector never reuses an old pool; a checksum beside the
file catches corruption, and any entry that does not verify is rebuilt,
never used.
"""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from study.atomic import atomic_path, write_text
from study.data.demos import Dataset
from study.provenance import code_digest, config_hash

POOL_CODE = "study.data.defects"  # make_dataset: the simulator, expert, demo model and injectors it imports
log = logging.getLogger(__name__)


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cached_dataset(
    cache_dir: Path, name: str, key: Mapping[str, Any], build: Callable[[], Dataset]
) -> Dataset:
    """Load the dataset for `key`, or build it and store it atomically."""
    digest = config_hash({"code": code_digest(POOL_CODE), **key})
    path = cache_dir / f"{name}-{digest}.npz"
    checksum = path.with_suffix(".sha256")
    if path.exists():
        try:
            if checksum.read_text().strip() != file_digest(path):
                raise ValueError("checksum mismatch")
            return Dataset.load(path)
        except Exception as err:  # any unreadable entry is rebuilt
            log.warning("dataset cache entry %s is corrupt (%s); rebuilding it", path.name, err)
    dataset = build()
    with atomic_path(path) as tmp:
        dataset.save(tmp)
        write_text(checksum, file_digest(tmp))
    return dataset
