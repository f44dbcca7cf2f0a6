"""On-disk cache of contaminated datasets, keyed by every value they depend on.

Jobs of the same (regime, seed) share one file. The key is a hash of the
generating config plus the source of the code that generates it, so editing
the simulator or an injector never reuses an old pool; a checksum beside the
file catches corruption, and any entry that does not verify is rebuilt,
never used.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from study.atomic import atomic_path, write_text
from study.demos import Dataset

PACKAGE = Path(__file__).resolve().parent
DATASET_CODE = ("sim.py", "expert.py", "demos.py", "defects.py")
log = logging.getLogger(__name__)


@functools.cache
def source_digest(*files: str) -> str:
    """Hash of the given `study/` source files (globs allowed), in name order."""
    h = hashlib.sha256()
    for pattern in files:
        for path in sorted(PACKAGE.glob(pattern)):
            h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()[:16]


def config_hash(values: Mapping[str, Any]) -> str:
    text = json.dumps(values, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cached_dataset(
    cache_dir: Path, name: str, key: Mapping[str, Any], build: Callable[[], Dataset]
) -> Dataset:
    """Load the dataset for `key`, or build it and store it atomically."""
    digest = config_hash({"code": source_digest(*DATASET_CODE), **key})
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
