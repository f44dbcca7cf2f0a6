"""Progress bars for long stages; quiet when stderr is not a terminal."""

from __future__ import annotations

# tqdm.std, not tqdm.auto: inside a Jupyter kernel tqdm.auto warns that ipywidgets is missing (on
# stderr, in the book's pages), and a bar there would be disabled anyway (stderr is no terminal).
from tqdm.std import tqdm


def progress(total: int, desc: str) -> tqdm:
    return tqdm(total=total, desc=desc, disable=None, mininterval=1.0, leave=False, dynamic_ncols=True)
