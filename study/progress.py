"""Progress bars for long stages; quiet when stderr is not a terminal."""

from __future__ import annotations

from tqdm.auto import tqdm


def progress(total: int, desc: str) -> tqdm:
    return tqdm(total=total, desc=desc, disable=None, mininterval=1.0, leave=False, dynamic_ncols=True)
