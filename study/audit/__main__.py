"""`python -m study.audit [-m] key=value ...`: audit a LeRobot or robomimic dataset (`study.audit.app`)."""

from study.audit.app import main

if __name__ == "__main__":
    main()
