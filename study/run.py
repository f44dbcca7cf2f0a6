"""`python -m study.run [-m] key=value ...`: one study job, or a sweep (see `study.pipeline.run`)."""

from study.pipeline.run import main

if __name__ == "__main__":
    main()
