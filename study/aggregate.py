"""`python -m study.aggregate [--outputs DIR]`: rebuild results.parquet (see `study.pipeline.aggregate`)."""

import sys

from study.pipeline.aggregate import main

if __name__ == "__main__":
    sys.exit(main())
